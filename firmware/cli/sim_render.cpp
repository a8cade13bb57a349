// SPDX-License-Identifier: Apache-2.0
#include "cli/sim_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "pirouette/common/rig.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/replay.h"
#include "pirouette/replay/writer.h"
#include "pirouette/sim/config.h"
#include "pirouette/sim/world.h"

namespace pirouette::cli {

namespace {

// Writes ground truth per row and hands the sim's true masks to the writer.
struct Hook : replay::CaptureHook {
	const firmware::SimMotion *motion = nullptr;
	sim::SimWorld *world = nullptr;
	bool masks = false;
	// Progress on stderr, at most every 2 s of wall time (a render of a few
	// seconds prints nothing).
	bool progress = false;
	uint64_t totalRows = 0, rows = 0;
	std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now(), last = start;
	void masksFor(const hal::FrameBuffer *const *frames, int n, const uint8_t **out) override
	{
		if (!masks)
			return;
		for (int i = 0; i < n; ++i)
			out[i] = frames[i] ? world->camera(i).maskOf(*frames[i]) : nullptr;
	}
	bool onRow(uint64_t frame, uint64_t slot, bool background, replay::RecordingWriter &w) override
	{
		++rows;
		if (progress) {
			const auto now = std::chrono::steady_clock::now();
			if (now - last >= std::chrono::seconds(2)) {
				last = now;
				const double el = std::chrono::duration<double>(now - start).count();
				fprintf(stderr,
					"pirouette sim render: %llu of %llu frames (%.0f%%), %.0f s, about %.0f s left\n",
					static_cast<unsigned long long>(rows),
					static_cast<unsigned long long>(totalRows),
					totalRows ? 100.0 * double(rows) / double(totalRows) : 0.0, el,
					rows ? el * double(totalRows - std::min(rows, totalRows)) / double(rows) : 0.0);
			}
		}
		if (background)
			return true;
		std::array<Eigen::Vector3d, body::kNumEvalJoints> j;
		motion->skeleton(slot, &j);
		for (int k = 0; k < body::kNumEvalJoints; ++k)
			w.addGroundTruth(frame, body::kEvalJointNames[static_cast<size_t>(k)],
					 j[static_cast<size_t>(k)].data());
		return true;
	}
};

} // namespace

void renderRecording(const RenderJob &job, RenderResult &result)
{
	common::Rig rig;
	std::string err;
	if (!common::loadRig(job.rigPath, rig, &err))
		throw std::runtime_error(err);
	sim::SimConfig cfg;
	if (!job.faults.empty() && !sim::loadSimConfig(job.faults, rig.cameraCount(), cfg, &err))
		throw std::runtime_error(err);
	cfg.cameras.resize(static_cast<size_t>(rig.cameraCount()));
	if (job.seed >= 0)
		cfg.seed = static_cast<uint64_t>(job.seed);
	if (job.bgFrames >= 0)
		cfg.backgroundFrames = static_cast<int>(job.bgFrames);

	firmware::SimMotion motion;
	firmware::MotionOptions mo = job.motion;
	mo.rateHz = rig.frameRateHz;
	mo.background = static_cast<uint64_t>(cfg.backgroundFrames);
	if (job.startSeconds >= 0)
		mo.start = static_cast<uint64_t>(std::llround(job.startSeconds * rig.frameRateHz));
	bool bvh = job.bvh;
	if (!job.clip.empty() && job.clip[0] == "synthetic")
		bvh = false;
	firmware::loadMotion(job.clip, mo, motion, &result.note);
	result.startFrame = mo.start;

	sim::SimWorld world;
	Status s = world.init(rig, cfg, &motion);
	if (!s)
		throw std::runtime_error(std::string("sim world: ") + s.message());
	world.setRenderMasks(job.masks);
	hal::TriggerConfig tc;
	tc.rateNum = static_cast<uint32_t>(std::lround(rig.frameRateHz * 1000));
	tc.rateDen = 1000;
	if (!world.trigger().configure(tc) || !world.trigger().start())
		throw std::runtime_error("sim trigger: configure/start failed");
	std::vector<hal::Camera *> cams;
	for (int i = 0; i < world.cameraCount(); ++i) {
		hal::CameraConfig cc;
		cc.width = static_cast<uint32_t>(rig.cameras[static_cast<size_t>(i)].imageWidth);
		cc.height = static_cast<uint32_t>(rig.cameras[static_cast<size_t>(i)].imageHeight);
		cc.fpsNum = tc.rateNum;
		cc.fpsDen = tc.rateDen;
		cc.bufferCount = 8; // frames of up to ~4 open edges are held by capture()
		Status c = world.camera(i).configure(cc);
		if (!c || !(c = world.camera(i).start()))
			throw std::runtime_error(std::string(world.camera(i).name()) + ": " + c.message());
		cams.push_back(&world.camera(i));
	}
	replay::RecordingWriter writer;
	if (!writer.begin(job.out, rig, job.force, &err))
		throw std::runtime_error(err);
	replay::CaptureOptions co;
	co.slots = motion.background + motion.frames;
	co.backgroundSlots = motion.background;
	Hook hook;
	hook.motion = &motion;
	hook.world = &world;
	hook.masks = job.masks;
	hook.progress = job.progress;
	hook.totalRows = co.slots;
	replay::CaptureStats stats;
	const auto t0 = std::chrono::steady_clock::now();
	s = replay::capture(world.trigger(), cams.data(), world.cameraCount(), world.clock(), co, writer, &hook, stats,
			    &err);
	if (!s)
		throw std::runtime_error(err);
	if (bvh) {
		std::vector<body::Pose<double>> used(motion.poses.begin(),
						     motion.poses.begin() + static_cast<long>(motion.frames));
		mocap::writeBvh(writer.tmpDir() + "/groundtruth.bvh", motion.model, used, rig.frameRateHz);
	}
	replay::RecordingMeta meta;
	meta.generator = std::string("pirouette sim render ") + PIROUETTE_VERSION;
	meta.clip = motion.clipName;
	meta.seed = cfg.seed;
	if (!writer.finish(meta, &err))
		throw std::runtime_error(err);
	result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
	result.rows = stats.rows;
	result.background = motion.background;
	result.motionFrames = motion.frames;
	result.seed = cfg.seed;
	result.cameras = world.cameraCount();
	result.dropped = stats.dropped;
	result.late = stats.late;
}

} // namespace pirouette::cli
