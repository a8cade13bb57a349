// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: a recording's frames.csv and groundtruth.csv
// (replay::Recording, outside input from converters and other datasets). The
// input is split at the first "\n=\n": frames.csv before, groundtruth.csv
// after; rig.yaml is a fixed 2-camera rig. Rows that load are mapped onto a
// replay clock, so timestamp overflow shows up under UBSan.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pirouette/common/rig.h"
#include "pirouette/replay/replay.h"

#include "fuzz_util.h"

namespace {

const std::array<const char *, 15> kNames = { "pelvis",  "thorax",     "head",    "l_shoulder", "l_elbow",
					      "l_wrist", "r_shoulder", "r_elbow", "r_wrist",    "l_hip",
					      "l_knee",  "l_ankle",    "r_hip",   "r_knee",     "r_ankle" };

class ZeroClock : public pirouette::hal::Clock
{
public:
	int64_t nowNs() const override { return 5; }
	void sleepUntilNs(int64_t) override {}
};

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	using namespace pirouette;
	static const bool once = [] {
		common::Rig rig;
		rig.cameras.push_back(common::lookAtCamera("a", { 0, 1000, -4000 }, { 0, 1000, 0 }, 32, 24, 60));
		rig.cameras.push_back(common::lookAtCamera("b", { 4000, 1000, 0 }, { 0, 1000, 0 }, 32, 24, 60));
		return bool(common::saveRig(fuzz::workDir() + "/rig.yaml", rig));
	}();
	if (!once)
		return 0;
	const std::string text(reinterpret_cast<const char *>(data), size);
	const size_t cut = text.find("\n=\n");
	fuzz::writeText("frames.csv", text.substr(0, cut));
	fuzz::writeText("groundtruth.csv", cut == std::string::npos ? std::string() : text.substr(cut + 3));
	replay::Recording rec;
	std::string err;
	if (!rec.open(fuzz::workDir(), &err))
		return 0;
	ZeroClock clock;
	replay::ReplaySession session(rec, clock, replay::Timing::AsFastAsPossible);
	int64_t acc = 0;
	for (const replay::RecordingRow &r : rec.rows()) {
		acc += session.mapNs(r.triggerNs);
		for (int c = 0; c < rec.cameraCount(); ++c)
			if (!r.dropped[size_t(c)])
				acc += session.mapNs(r.camNs[size_t(c)]);
	}
	std::vector<replay::GroundTruthFrame> gt;
	(void)rec.loadGroundTruth(kNames, gt, &err);
	return int(acc & 0);
}
