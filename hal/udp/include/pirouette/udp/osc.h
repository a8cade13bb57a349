// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstddef>
#include <cstdint>

namespace pirouette::udp {

// OSC 1.0 encoder into a caller-provided buffer: no allocation, big-endian,
// 4-byte padding, bundles with size-prefixed elements. On overflow the writer
// latches an error and later calls do nothing.
class OscWriter
{
public:
	static constexpr uint64_t kImmediately = 1; // OSC timetag "now"

	OscWriter(uint8_t *buf, size_t capacity) : buf_(buf), cap_(capacity) {}

	void beginBundle(uint64_t timetag = kImmediately);
	// Starts a message (inside a bundle it is size-prefixed). tags without
	// the leading comma, e.g. "hhhi".
	void beginMessage(const char *address, const char *tags);
	void i(int32_t v);
	void h(int64_t v);
	void f(float v);
	void s(const char *v);
	void t(uint64_t v);
	void endMessage();

	bool ok() const { return ok_; }
	size_t size() const { return len_; }
	const uint8_t *data() const { return buf_; }
	void reset() { len_ = 0, ok_ = true, inBundle_ = false, sizeAt_ = 0; }

private:
	void raw(const void *p, size_t n);
	void str(const char *v);
	void be32(uint32_t v);
	void be64(uint64_t v);

	uint8_t *buf_;
	size_t cap_;
	size_t len_ = 0;
	bool ok_ = true;
	bool inBundle_ = false;
	size_t sizeAt_ = 0;
};

} // namespace pirouette::udp
