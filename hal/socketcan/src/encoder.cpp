// SPDX-License-Identifier: Apache-2.0
#include "pirouette/socketcan/encoder.h"

#include <cmath>

namespace pirouette::socketcan {

namespace {

// Physical -> raw with rounding and saturation to the signal's width.
uint64_t rawSigned(float phys, double factor, unsigned len)
{
	double r = std::nearbyint(static_cast<double>(phys) / factor);
	double lo = -std::ldexp(1.0, static_cast<int>(len) - 1);
	double hi = std::ldexp(1.0, static_cast<int>(len) - 1) - 1;
	if (!(r >= lo)) // also catches NaN
		r = std::isnan(r) ? 0 : lo;
	if (r > hi)
		r = hi;
	return static_cast<uint64_t>(static_cast<int64_t>(r));
}

uint64_t rawUnsigned(double phys, double factor, unsigned len)
{
	double r = std::nearbyint(phys / factor);
	double hi = std::ldexp(1.0, static_cast<int>(len)) - 1;
	if (!(r >= 0))
		r = 0;
	if (r > hi)
		r = hi;
	return static_cast<uint64_t>(r);
}

constexpr double kMm = 0.5;            // mm per bit, positions
constexpr double kQuat = 1.0 / 8192.0; // quaternion components
constexpr double kRad = 0.0001;        // rad per bit, joint angles
constexpr double kConfidence = 0.004;

} // namespace

void putBits(uint8_t *data, unsigned start, unsigned len, uint64_t raw)
{
	for (unsigned i = 0; i < len; ++i) {
		unsigned pos = start + i;
		uint8_t mask = static_cast<uint8_t>(1u << (pos % 8));
		if ((raw >> i) & 1u)
			data[pos / 8] |= mask;
		else
			data[pos / 8] &= static_cast<uint8_t>(~mask);
	}
}

void encodePose(const hal::PoseMessage &pose, uint64_t sinkDrops, CanFrame *out)
{
	const uint64_t seq8 = pose.frameSeq & 0xff;
	int n = 0;
	auto frame = [&](uint32_t id) -> CanFrame & {
		CanFrame &f = out[n++];
		f = CanFrame{};
		f.id = id;
		f.len = 8;
		return f;
	};

	CanFrame &h = frame(kIdHeader);
	putBits(h.data, 0, 32, pose.frameSeq & 0xffffffffu);
	putBits(h.data, 32, 16, pose.status & 0xffffu);
	putBits(h.data, 48, 8, rawUnsigned(pose.confidence, kConfidence, 8));
	putBits(h.data, 56, 4, pose.camerasUsed > 15 ? 15 : pose.camerasUsed);
	putBits(h.data, 60, 4, pose.camerasTotal > 15 ? 15 : pose.camerasTotal);

	CanFrame &t = frame(kIdTime);
	putBits(t.data, 0, 8, seq8);
	// Microseconds of the monotonic clock, modulo 2^32 (receivers unwrap).
	putBits(t.data, 8, 32, static_cast<uint64_t>(pose.exposureMidNs / 1000) & 0xffffffffu);
	putBits(t.data, 40, 24,
		// In double: the int64 difference of two arbitrary stamps can overflow
		// (found by fuzz_can_encoder).
		rawUnsigned((static_cast<double>(pose.publishNs) - static_cast<double>(pose.exposureMidNs)) / 1000.0,
			    1.0, 24));

	CanFrame &p = frame(kIdRootPos);
	putBits(p.data, 0, 8, seq8);
	for (int k = 0; k < 3; ++k)
		putBits(p.data, 8 + 16 * static_cast<unsigned>(k), 16, rawSigned(pose.rootPositionMm[k], kMm, 16));
	putBits(p.data, 56, 8, sinkDrops & 0xff);

	CanFrame &q = frame(kIdRootQuat);
	putBits(q.data, 0, 8, seq8);
	for (int k = 0; k < 4; ++k)
		putBits(q.data, 8 + 14 * static_cast<unsigned>(k), 14, rawSigned(pose.rootQuat[k], kQuat, 14));

	for (int a = 0; a < kAngleFrames; ++a) {
		CanFrame &f = frame(kIdAngles + static_cast<uint32_t>(a));
		putBits(f.data, 0, 8, seq8);
		for (int k = 0; k < 3; ++k) {
			int i = 3 * a + k;
			if (i < hal::PoseMessage::kJointAngles)
				putBits(f.data, 8 + 16 * static_cast<unsigned>(k), 16,
					rawSigned(pose.jointAnglesRad[i], kRad, 16));
		}
	}

	for (int j = 0; j < hal::PoseMessage::kEvalJoints; ++j) {
		CanFrame &f = frame(kIdJoints + static_cast<uint32_t>(j));
		putBits(f.data, 0, 8, seq8);
		for (int k = 0; k < 3; ++k)
			putBits(f.data, 8 + 16 * static_cast<unsigned>(k), 16, rawSigned(pose.jointsMm[j][k], kMm, 16));
	}
}

void encodeStatus(const hal::StatusRecord &r, CanFrame &out)
{
	out = CanFrame{};
	out.id = kIdStatus;
	out.len = 8;
	int present = 0;
	const int cams =
		r.cameraCount > hal::StatusRecord::kMaxCameras ? hal::StatusRecord::kMaxCameras : r.cameraCount;
	for (int i = 0; i < cams; ++i)
		present += r.cameras[i].present ? 1 : 0;
	const unsigned slot = r.modelSlot == 'A' ? 1 : r.modelSlot == 'B' ? 2 : r.modelSlot == 'F' ? 3 : 0;
	putBits(out.data, 0, 4, static_cast<uint64_t>(r.state));
	putBits(out.data, 4, 2, slot);
	putBits(out.data, 6, 1, r.signatureState == 1 ? 1 : 0);
	putBits(out.data, 8, 10, rawUnsigned(r.fps, 0.1, 10));
	putBits(out.data, 18, 4, static_cast<uint64_t>(present));
	putBits(out.data, 22, 4, static_cast<uint64_t>(cams));
	putBits(out.data, 26, 16, r.deadlineMisses & 0xffff);
	putBits(out.data, 42, 12, r.skippedTriggerSlots & 0xfff);
	putBits(out.data, 54, 2, r.canState > 3 ? 3 : r.canState);
	putBits(out.data, 56, 8, rawUnsigned(static_cast<double>(r.uptimeS) / 60.0, 1.0, 8));
}

} // namespace pirouette::socketcan
