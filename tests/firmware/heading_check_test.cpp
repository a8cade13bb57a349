// SPDX-License-Identifier: Apache-2.0
// How the pipeline finds the subject's heading, on the simulated rig
// rendering a real jumping jack (CMU 14_14, the nearly front/back-symmetric
// case of docs/results.md): the front/back check
// (PipelineConfig::headingCheckFrames) and the heading search when the
// subject walks into an empty scene. The tracker is an oracle that reports
// the true pose -- turned by 180 degrees about the vertical while its last
// reinitialisation hint pointed the wrong way -- so the tests isolate the
// pipeline's decisions from the filter. A late reversal (the filter drifting
// onto the turned heading in mid-track) is played by the oracle turning on
// its own at a given frame.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/common/rig.h"
#include "pirouette/core/model_adapter.h"
#include "pirouette/sim/world.h"

#include "../hal/sim/sim_test_util.h"
#include "loop.h"
#include "loop_pipeline.h"
#include "sim_motion.h"

using namespace pirouette;
using namespace pirouette::firmware;

namespace {

Eigen::Quaternionf halfTurn() { return Eigen::Quaternionf(0.f, 0.f, 1.f, 0.f); }

void store(const Eigen::Quaternionf &q, float out[4])
{
	out[0] = q.w();
	out[1] = q.x();
	out[2] = q.y();
	out[3] = q.z();
}

class OracleTracker : public core::PoseTracker
{
public:
	const SimMotion *motion = nullptr;
	uint64_t slot = 0;   // set by the test before each frame
	bool turned = false; // the last hint was more than 90 degrees off the truth
	int reinitialisations = 0;
	uint64_t turnAtSlot = UINT64_MAX; // late reversal: turns by itself at this slot

	const char *name() const override { return "oracle"; }
	void reinitialise(const core::RootHint &hint) override
	{
		const Eigen::Quaternionf h(hint.rootQuat[0], hint.rootQuat[1], hint.rootQuat[2], hint.rootQuat[3]);
		turned = h.angularDistance(truth().root) > float(M_PI / 2);
		reinitialisations++;
		report();
	}
	Status predict() override
	{
		if (slot == turnAtSlot)
			turned = !turned;
		report();
		return Status::ok();
	}
	int predictedPoses(core::Pose *out, int max) const override
	{
		if (max < 1)
			return 0;
		out[0] = estimate_.pose;
		return 1;
	}
	Status update(core::Scorer &) override { return Status::ok(); }
	const core::PoseEstimate &estimate() const override { return estimate_; }
	const core::TrackerCounters &counters() const override { return counters_; }
	int particleCount() const override { return 1; }

private:
	body::Pose<float> truth() const { return motion->poses[motion->index(slot)].cast<float>(); }
	void report()
	{
		const body::Pose<float> p = truth();
		core::Pose &e = estimate_.pose;
		e.jointAngleCount = body::kNumDof;
		for (int j = 0; j < body::kNumDof; ++j)
			e.jointAngles[j] = p.theta[size_t(j)];
		store(turned ? (halfTurn() * p.root).normalized() : p.root, e.rootQuat);
		for (int c = 0; c < 3; ++c)
			e.rootPos[c] = p.rootPos[c];
		estimate_.confidence = 1.f;
	}
	core::PoseEstimate estimate_{};
	core::TrackerCounters counters_{};
};

struct Outcome {
	uint64_t flips = 0, lateFlips = 0, tracked = 0;
	// Before the oracle's late reversal (all of the run without one).
	uint64_t flipsBeforeLateTurn = 0;
	int turnedFramesBeforeLateTurn = 0;
	int turnedFrames = 0, longestTurnedRun = 0; // frames the oracle reported turned, tracked
	bool endedTurned = true;
	// At the first frame with the subject in view: the pipeline reinitialised
	// (searched) and tracked.
	bool searchedOnEntry = false, trackedOnEntry = false;
};

enum class Start { Seeded, SeededTurned, EmptyScene };

// The rendered frames, shared by every test: the frame loop runs once over
// the simulated rig (20 background frames, kEmptyFrames of empty scene, then
// kSubjectFrames of the subject) and a capturing processor keeps copies of
// its frame sets; each test then replays them into its own pipeline. The
// renders and the frame loop are the same as running each test live; only
// the rendering is not repeated per test.
constexpr uint64_t kEmptyFrames = 8;
constexpr uint64_t kBackground = 20 + kEmptyFrames;
constexpr uint64_t kSubjectFrames = 48;

struct Capture : FrameProcessor {
	struct Set {
		FrameInput input;
		std::array<std::vector<uint8_t>, kMaxCameras> pixels;
	};
	std::vector<Set> sets;
	Status process(const FrameInput &in, hal::PoseMessage &, StageTimes &) override
	{
		Set &s = sets.emplace_back();
		s.input = in;
		for (int c = 0; c < in.cameraCount; ++c) {
			const FrameImage &im = in.images[size_t(c)];
			s.pixels[size_t(c)].assign(im.data, im.data + size_t(im.stride) * size_t(im.height));
		}
		return Status::ok();
	}
	// The captured set with its images pointing at the copies.
	FrameInput input(size_t i) const
	{
		FrameInput in = sets[i].input;
		for (int c = 0; c < in.cameraCount; ++c)
			in.images[size_t(c)].data = sets[i].pixels[size_t(c)].data();
		return in;
	}
};

struct Scene {
	common::Rig rig;
	SimMotion motion;
	Capture frames;
};

const Scene &scene()
{
	static const Scene *s = [] {
		auto *sc = new Scene;
		std::string err;
		EXPECT_TRUE(
			common::loadRig(std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/sim5.yaml", sc->rig, &err))
			<< err;
		MotionOptions mo;
		mo.rateHz = sc->rig.frameRateHz;
		mo.background = kBackground;
		mo.frames = kSubjectFrames;
		const std::string clips = std::string(PIROUETTE_TEST_DATA_DIR) + "/learn/clips/";
		loadMotion({ clips + "14.asf", clips + "14_14_jj.amc" }, mo, sc->motion);
		sim::SimWorld world;
		sim::SimConfig simc;
		simc.backgroundFrames = uint32_t(kBackground);
		EXPECT_TRUE(world.init(sc->rig, simc, &sc->motion));
		std::array<hal::Camera *, kMaxCameras> cams{};
		sim::test::startAll(world);
		for (int c = 0; c < world.cameraCount(); ++c)
			cams[size_t(c)] = &world.camera(c);
		world.clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);
		struct NullSink : hal::PoseSink {
			const char *name() const override { return "null"; }
			Status publish(const hal::PoseMessage &) override { return Status::ok(); }
		} sink;
		hal::PoseSink *sinks[1] = { &sink };
		FrameLoop loop;
		EXPECT_TRUE(loop.init(world.trigger(), cams.data(), world.cameraCount(), world.clock(), world.clock(),
				      sc->frames, sinks, 1));
		for (uint64_t i = 0; i < kBackground + kSubjectFrames; ++i) {
			const Status st = loop.runOnce();
			EXPECT_TRUE(st) << st.message();
		}
		EXPECT_EQ(sc->frames.sets.size(), size_t(kBackground + kSubjectFrames));
		return sc;
	}();
	return *s;
}

// The pipeline over the first kBackground + frames captured sets (the
// pipeline reports the empty-scene frames lost and scatters the particles
// blind). lateTurn: frames after the start at which the oracle reverses by
// itself (0: never); frames: subject frames (<= kSubjectFrames).
Outcome run(Start start, int checkFrames = PipelineConfig{}.headingCheckFrames, uint64_t lateTurn = 0,
	    uint64_t frames = 18, float steadyMargin = PipelineConfig{}.headingSteadyMargin)
{
	Outcome r;
	const Scene &sc = scene();
	EXPECT_LE(frames, kSubjectFrames);
	const SimMotion &motion = sc.motion;
	const body::BodyModelF body = motion.model.cast<float>();
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes{};
	const int nb = core::defaultBlobShapes(body, shapes);
	OracleTracker oracle;
	oracle.motion = &motion;
	if (lateTurn > 0)
		oracle.turnAtSlot = kBackground + lateTurn;
	PipelineConfig pc;
	pc.headingCheckFrames = checkFrames;
	pc.headingSteadyMargin = steadyMargin;
	TrackingPipeline pipeline;
	hal::MonotonicClock perf;
	EXPECT_TRUE(pipeline.init(sc.rig, body, { shapes.data(), size_t(nb) }, oracle, perf, pc));
	int run = 0;
	for (uint64_t i = 0; i < kBackground + frames && i < sc.frames.sets.size(); ++i) {
		oracle.slot = i;
		if (i == kBackground && start != Start::EmptyScene) {
			// The known start, as `pirouette track --init-from-groundtruth`.
			const body::Pose<float> p = motion.poses[motion.index(i)].cast<float>();
			core::RootHint h;
			store(start == Start::SeededTurned ? (halfTurn() * p.root).normalized() : p.root, h.rootQuat);
			for (int c = 0; c < 3; ++c)
				h.rootPos[c] = p.rootPos[c];
			pipeline.seed(h);
		}
		const uint64_t reinits = pipeline.counters().reinitialisations;
		const uint64_t tracked = pipeline.counters().trackedFrames;
		hal::PoseMessage out{};
		StageTimes times;
		const Status s = pipeline.process(sc.frames.input(size_t(i)), out, times);
		EXPECT_TRUE(s) << s.message();
		if (i < oracle.turnAtSlot)
			r.flipsBeforeLateTurn = pipeline.counters().headingFlips;
		if (i == kBackground) {
			r.searchedOnEntry = pipeline.counters().reinitialisations > reinits;
			r.trackedOnEntry = pipeline.counters().trackedFrames > tracked;
		}
		// The pose published this frame faced the wrong way.
		if (pipeline.counters().trackedFrames > tracked && pipeline.tracking()) {
			const Eigen::Quaternionf e(
				pipeline.estimate().pose.rootQuat[0], pipeline.estimate().pose.rootQuat[1],
				pipeline.estimate().pose.rootQuat[2], pipeline.estimate().pose.rootQuat[3]);
			const bool wrong =
				e.angularDistance(motion.poses[motion.index(i)].cast<float>().root) > float(M_PI / 2);
			r.turnedFrames += wrong;
			if (i < oracle.turnAtSlot)
				r.turnedFramesBeforeLateTurn += wrong;
			run = wrong ? run + 1 : 0;
			r.longestTurnedRun = std::max(r.longestTurnedRun, run);
		}
	}
	r.flips = pipeline.counters().headingFlips;
	r.lateFlips = pipeline.counters().headingLateFlips;
	r.tracked = pipeline.counters().trackedFrames;
	r.endedTurned = oracle.turned;
	return r;
}

} // namespace

TEST(HeadingCheck, TurnsAStartFacingTheWrongWay)
{
	const Outcome r = run(Start::SeededTurned);
	EXPECT_GE(r.tracked, 14u);
	EXPECT_EQ(r.flips, 1u);
	EXPECT_EQ(r.lateFlips, 0u);
	EXPECT_FALSE(r.endedTurned);
	EXPECT_LE(r.longestTurnedRun, 15);
}

// A right start that reverses later: the oracle turns by itself at frame
// kLateTurn, after the acquisition window (12 frames) and a full steady
// window. One run serves two tests (the renders and the evidence are the
// expensive part under ASan).
constexpr uint64_t kLateTurn = 26;
const Outcome &lateReversalRun()
{
	static const Outcome r = run(Start::Seeded, PipelineConfig{}.headingCheckFrames, kLateTurn, 48);
	return r;
}

// Until the late reversal, a start facing the right way is kept: neither the
// acquisition nor kLateTurn - 12 steady checks turn it.
TEST(HeadingCheck, KeepsAStartFacingTheRightWay)
{
	const Outcome &r = lateReversalRun();
	EXPECT_GE(r.tracked, 44u);
	EXPECT_EQ(r.flipsBeforeLateTurn, 0u);
	EXPECT_EQ(r.turnedFramesBeforeLateTurn, 0);
}

// ... and the steady phase notices the late reversal within 15 frames, and
// turns once.
TEST(HeadingCheck, NoticesALateReversal)
{
	const Outcome &r = lateReversalRun();
	EXPECT_EQ(r.flips, 1u);
	EXPECT_EQ(r.lateFlips, 1u);
	EXPECT_FALSE(r.endedTurned);
	EXPECT_GT(r.turnedFrames, 0);
	EXPECT_LE(r.longestTurnedRun, 15);
}

// Without the steady phase the late reversal stays (what the check guards).
TEST(HeadingCheck, WithoutTheSteadyPhaseALateReversalStays)
{
	const Outcome r = run(Start::Seeded, PipelineConfig{}.headingCheckFrames, kLateTurn, 48, -1.f);
	EXPECT_EQ(r.flips, 0u);
	EXPECT_TRUE(r.endedTurned);
	EXPECT_GT(r.longestTurnedRun, 15);
}

// The check is what turns it: without it the wrong start stays wrong.
TEST(HeadingCheck, WithoutTheCheckAWrongStartStaysWrong)
{
	const Outcome r = run(Start::SeededTurned, 0);
	EXPECT_GE(r.tracked, 14u);
	EXPECT_EQ(r.flips, 0u);
	EXPECT_TRUE(r.endedTurned);
}

// The subject walks into an empty scene: the particles were scattered over
// every heading on the empty frames, and the first good fit from them says
// nothing of the heading, so the pipeline searches on that frame.
TEST(HeadingCheck, SubjectWalkingInIsAcquiredBySearch)
{
	const Outcome r = run(Start::EmptyScene);
	EXPECT_TRUE(r.searchedOnEntry);
	EXPECT_TRUE(r.trackedOnEntry);
	EXPECT_GE(r.tracked, 14u);
	EXPECT_FALSE(r.endedTurned);
}
