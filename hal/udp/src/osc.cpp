// SPDX-License-Identifier: Apache-2.0
#include "pirouette/udp/osc.h"

#include <cstring>

namespace pirouette::udp {

void OscWriter::raw(const void *p, size_t n)
{
	if (!ok_ || len_ + n > cap_) {
		ok_ = false;
		return;
	}
	std::memcpy(buf_ + len_, p, n);
	len_ += n;
}

void OscWriter::str(const char *v)
{
	size_t n = std::strlen(v);
	raw(v, n);
	// At least one NUL, padded to a multiple of 4.
	static const uint8_t zeros[4] = {};
	raw(zeros, 4 - (n % 4));
}

void OscWriter::be32(uint32_t v)
{
	uint8_t b[4] = { static_cast<uint8_t>(v >> 24), static_cast<uint8_t>(v >> 16), static_cast<uint8_t>(v >> 8),
			 static_cast<uint8_t>(v) };
	raw(b, 4);
}

void OscWriter::be64(uint64_t v)
{
	be32(static_cast<uint32_t>(v >> 32));
	be32(static_cast<uint32_t>(v));
}

void OscWriter::beginBundle(uint64_t timetag)
{
	reset();
	str("#bundle");
	be64(timetag);
	inBundle_ = true;
}

void OscWriter::beginMessage(const char *address, const char *tags)
{
	if (inBundle_) {
		sizeAt_ = len_;
		be32(0); // patched in endMessage()
	}
	str(address);
	if (!ok_ || len_ + 1 > cap_) {
		ok_ = false;
		return;
	}
	buf_[len_++] = ',';
	size_t n = std::strlen(tags);
	raw(tags, n);
	static const uint8_t zeros[4] = {};
	raw(zeros, 4 - ((n + 1) % 4));
}

void OscWriter::i(int32_t v) { be32(static_cast<uint32_t>(v)); }

void OscWriter::h(int64_t v) { be64(static_cast<uint64_t>(v)); }

void OscWriter::f(float v)
{
	uint32_t u;
	std::memcpy(&u, &v, 4);
	be32(u);
}

void OscWriter::s(const char *v) { str(v); }

void OscWriter::t(uint64_t v) { be64(v); }

void OscWriter::endMessage()
{
	if (!inBundle_ || !ok_)
		return;
	uint32_t n = static_cast<uint32_t>(len_ - sizeAt_ - 4);
	buf_[sizeAt_] = static_cast<uint8_t>(n >> 24);
	buf_[sizeAt_ + 1] = static_cast<uint8_t>(n >> 16);
	buf_[sizeAt_ + 2] = static_cast<uint8_t>(n >> 8);
	buf_[sizeAt_ + 3] = static_cast<uint8_t>(n);
}

} // namespace pirouette::udp
