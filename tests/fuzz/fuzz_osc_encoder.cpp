// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the OSC/VMC encoder (udp::OscSink::encode) on any pose
// the tracker could hand it (NaN, +-inf, huge values, any status, bones on or
// off) and any address root. Input: the pose (fuzz_pose_input.h), one byte
// schema (even: native, odd: VMC), then the root string. A crash or
// sanitizer report is a bug; so is a sink that opens (accepts its options)
// and then writes a datagram an OSC 1.0 receiver cannot parse: every
// datagram is walked as a bundle of size-prefixed messages with padded
// strings, valid type tags and addresses made of OSC's allowed characters.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "pirouette/hal/clock.h"
#include "pirouette/udp/osc_sink.h"

#include "fuzz_pose_input.h"

namespace {

using namespace pirouette;

class NullIo final : public udp::UdpIo
{
public:
	int open(const SocketOptions &) override { return 3; }
	int close(int) override { return 0; }
	int sendTo(int, const void *, size_t size, const Endpoint &) override { return int(size); }
};

class FixedClock final : public hal::Clock
{
public:
	int64_t nowNs() const override { return 123'456'789; }
	void sleepUntilNs(int64_t) override {}
};

uint32_t be32(const uint8_t *p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

// A NUL-terminated string padded to 4 bytes inside [p, end); its padded length, 0 if malformed.
size_t oscString(const uint8_t *p, const uint8_t *end)
{
	const uint8_t *z = static_cast<const uint8_t *>(std::memchr(p, 0, size_t(end - p)));
	if (!z)
		return 0;
	const size_t n = size_t(z - p) + 1, padded = (n + 3) & ~size_t(3);
	if (padded > size_t(end - p))
		return 0;
	for (size_t i = n; i < padded; ++i)
		if (p[i] != 0)
			return 0;
	return padded;
}

bool addressOk(const uint8_t *a)
{
	if (a[0] != '/')
		return false;
	for (; *a; ++a)
		if (*a < 0x21 || *a > 0x7e || std::strchr(" #*,?[]{}", *a))
			return false;
	return true;
}

bool messageOk(const uint8_t *p, const uint8_t *end)
{
	const size_t al = oscString(p, end);
	if (!al || !addressOk(p))
		return false;
	p += al;
	const size_t tl = oscString(p, end);
	if (!tl || p[0] != ',')
		return false;
	const uint8_t *tags = p + 1;
	p += tl;
	for (; *tags; ++tags) {
		switch (*tags) {
		case 'i':
		case 'f':
			p += 4;
			break;
		case 'h':
		case 't':
			p += 8;
			break;
		case 's': {
			if (p >= end)
				return false;
			const size_t sl = oscString(p, end);
			if (!sl)
				return false;
			p += sl;
			break;
		}
		default:
			return false;
		}
		if (p > end)
			return false;
	}
	return p == end;
}

bool bundleOk(const uint8_t *b, size_t n)
{
	if (n < 16 || n % 4 || std::memcmp(b, "#bundle", 8) != 0)
		return false;
	size_t at = 16;
	int messages = 0;
	while (at < n) {
		if (n - at < 4)
			return false;
		const uint32_t len = be32(b + at);
		at += 4;
		if (len == 0 || len % 4 || len > n - at || !messageOk(b + at, b + at + len))
			return false;
		at += len;
		++messages;
	}
	return messages > 0;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	fuzz::ByteReader r(data, size);
	const hal::PoseMessage pose = fuzz::readPose(r);
	udp::OscSinkOptions o;
	o.schema = (r.take<uint8_t>() & 1) ? udp::OscSinkOptions::Schema::Vmc : udp::OscSinkOptions::Schema::Pirouette;
	if (r.restSize() > 0) {
		const size_t n = r.restSize() < sizeof(o.root) - 1 ? r.restSize() : sizeof(o.root) - 1;
		std::memcpy(o.root, r.rest(), n);
		o.root[n] = '\0';
	}
	NullIo io;
	FixedClock clock;
	udp::OscSink sink(io, clock, o);
	const bool opened = bool(sink.open());
	static uint8_t buf[65536];
	const int parts = sink.datagrams(pose);
	for (int part = 0; part < parts; ++part) {
		const size_t n = sink.encode(pose, part, buf, sizeof(buf));
		if (!opened)
			continue; // refused options: only no crash
		if (n == 0 || n > 1472 || !bundleOk(buf, n))
			abort(); // an accepted sink wrote a datagram an OSC receiver cannot parse
	}
	if (opened)
		(void)sink.publish(pose);
	return 0;
}
