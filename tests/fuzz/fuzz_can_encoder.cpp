// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the CAN pose encoder (socketcan::encodePose) on any pose
// the tracker could hand it (NaN, +-inf, huge values, extreme timestamps).
// Input: the pose (fuzz_pose_input.h), then the sink's drop counter. A
// crash or sanitizer report (signed overflow included) is a bug; so is a
// frame outside the DBC's layout, or a finite in-range value that does not
// come back within half a step (NaN must encode as 0, out-of-range values
// saturate).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "pirouette/socketcan/encoder.h"

#include "fuzz_pose_input.h"

namespace {

using namespace pirouette;

uint64_t getBits(const uint8_t *d, unsigned start, unsigned len)
{
	uint64_t v = 0;
	for (unsigned i = 0; i < len; ++i)
		v |= uint64_t((d[(start + i) / 8] >> ((start + i) % 8)) & 1u) << i;
	return v;
}

int64_t signedBits(const uint8_t *d, unsigned start, unsigned len)
{
	const uint64_t v = getBits(d, start, len);
	return (v >> (len - 1)) & 1 ? int64_t(v) - (int64_t(1) << len) : int64_t(v);
}

// The decoded value against the physical one: NaN -> 0, saturation at the ends.
void check(float phys, int64_t raw, double factor, unsigned len)
{
	const double lo = -std::ldexp(1.0, int(len) - 1), hi = std::ldexp(1.0, int(len) - 1) - 1;
	double want;
	if (std::isnan(phys))
		want = 0;
	else {
		want = std::nearbyint(double(phys) / factor);
		want = want < lo ? lo : want > hi ? hi : want;
	}
	if (double(raw) != want)
		abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	fuzz::ByteReader r(data, size);
	const hal::PoseMessage pose = fuzz::readPose(r);
	const uint64_t drops = r.take<uint64_t>();
	socketcan::CanFrame f[socketcan::kFramesPerPose];
	socketcan::encodePose(pose, drops, f);
	for (int i = 0; i < socketcan::kFramesPerPose; ++i) {
		const uint32_t want = i < 4 ? socketcan::kIdHeader + uint32_t(i)
				      : i < 4 + socketcan::kAngleFrames
					      ? socketcan::kIdAngles + uint32_t(i - 4)
					      : socketcan::kIdJoints + uint32_t(i - 4 - socketcan::kAngleFrames);
		if (f[i].id != want || f[i].len != 8)
			abort();
		if (i > 0 && getBits(f[i].data, 0, 8) != (pose.frameSeq & 0xff)) // Seq8
			abort();
	}
	if (getBits(f[0].data, 0, 32) != (pose.frameSeq & 0xffffffffu))
		abort();
	for (int k = 0; k < 3; ++k)
		check(pose.rootPositionMm[k], signedBits(f[2].data, 8 + 16 * unsigned(k), 16), 0.5, 16);
	for (int k = 0; k < 4; ++k)
		check(pose.rootQuat[k], signedBits(f[3].data, 8 + 14 * unsigned(k), 14), 1.0 / 8192.0, 14);
	for (int i = 0; i < hal::PoseMessage::kJointAngles; ++i)
		check(pose.jointAnglesRad[i], signedBits(f[4 + i / 3].data, 8 + 16 * unsigned(i % 3), 16), 0.0001, 16);
	for (int j = 0; j < hal::PoseMessage::kEvalJoints; ++j)
		for (int k = 0; k < 3; ++k)
			check(pose.jointsMm[j][k],
			      signedBits(f[4 + socketcan::kAngleFrames + j].data, 8 + 16 * unsigned(k), 16), 0.5, 16);
	return 0;
}
