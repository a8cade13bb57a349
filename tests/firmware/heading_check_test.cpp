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
	int turnedFrames = 0, longestTurnedRun = 0; // frames the oracle reported turned, tracked
	bool endedTurned = true;
	// At the first frame with the subject in view: the pipeline reinitialised
	// (searched) and tracked.
	bool searchedOnEntry = false, trackedOnEntry = false;
};

enum class Start { Seeded, SeededTurned, EmptyScene };

// emptyFrames: frames of empty scene after the 20 the background is learnt
// from (the pipeline reports them lost and scatters the particles blind).
// lateTurn: frames after the start at which the oracle reverses by itself
// (0: never); frames: subject frames rendered.
Outcome run(Start start, int checkFrames = PipelineConfig{}.headingCheckFrames, uint64_t emptyFrames = 2,
	    uint64_t lateTurn = 0, uint64_t frames = 18, float steadyMargin = PipelineConfig{}.headingSteadyMargin)
{
	const uint64_t background = 20 + emptyFrames;
	Outcome r;
	common::Rig rig;
	std::string err;
	EXPECT_TRUE(common::loadRig(std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/sim5.yaml", rig, &err)) << err;
	SimMotion motion;
	MotionOptions mo;
	mo.rateHz = rig.frameRateHz;
	mo.background = background;
	mo.frames = frames;
	const std::string clips = std::string(PIROUETTE_TEST_DATA_DIR) + "/learn/clips/";
	loadMotion({ clips + "14.asf", clips + "14_14_jj.amc" }, mo, motion);
	sim::SimWorld world;
	sim::SimConfig sc;
	sc.backgroundFrames = uint32_t(background);
	EXPECT_TRUE(world.init(rig, sc, &motion));
	std::array<hal::Camera *, kMaxCameras> cams{};
	sim::test::startAll(world);
	for (int c = 0; c < world.cameraCount(); ++c)
		cams[size_t(c)] = &world.camera(c);
	world.clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);

	const body::BodyModelF body = motion.model.cast<float>();
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes{};
	const int nb = core::defaultBlobShapes(body, shapes);
	OracleTracker oracle;
	oracle.motion = &motion;
	if (lateTurn > 0)
		oracle.turnAtSlot = background + lateTurn;
	PipelineConfig pc;
	pc.headingCheckFrames = checkFrames;
	pc.headingSteadyMargin = steadyMargin;
	TrackingPipeline pipeline;
	EXPECT_TRUE(pipeline.init(rig, body, { shapes.data(), size_t(nb) }, oracle, world.clock(), pc));
	struct NullSink : hal::PoseSink {
		const char *name() const override { return "null"; }
		Status publish(const hal::PoseMessage &) override { return Status::ok(); }
	} sink;
	hal::PoseSink *sinks[1] = { &sink };
	FrameLoop loop;
	EXPECT_TRUE(loop.init(world.trigger(), cams.data(), world.cameraCount(), world.clock(), world.clock(), pipeline,
			      sinks, 1));
	int run = 0;
	for (uint64_t i = 0; i < background + frames; ++i) {
		oracle.slot = i;
		if (i == background && start != Start::EmptyScene) {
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
		const Status s = loop.runOnce();
		EXPECT_TRUE(s) << s.message();
		if (i == background) {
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

// A track that was right at acquisition and reverses later (frame 20, after
// the acquisition window): the steady phase notices it within 15 frames,
// and turns once.
TEST(HeadingCheck, NoticesALateReversal)
{
	const Outcome r = run(Start::Seeded, PipelineConfig{}.headingCheckFrames, 2, 20, 48);
	EXPECT_GE(r.tracked, 44u);
	EXPECT_EQ(r.flips, 1u);
	EXPECT_EQ(r.lateFlips, 1u);
	EXPECT_FALSE(r.endedTurned);
	EXPECT_GT(r.turnedFrames, 0);
	EXPECT_LE(r.longestTurnedRun, 15);
}

// Without the steady phase the late reversal stays (what the check guards).
TEST(HeadingCheck, WithoutTheSteadyPhaseALateReversalStays)
{
	const Outcome r = run(Start::Seeded, PipelineConfig{}.headingCheckFrames, 2, 20, 48, -1.f);
	EXPECT_EQ(r.flips, 0u);
	EXPECT_TRUE(r.endedTurned);
	EXPECT_GT(r.longestTurnedRun, 15);
}

TEST(HeadingCheck, KeepsAStartFacingTheRightWay)
{
	const Outcome r = run(Start::Seeded, PipelineConfig{}.headingCheckFrames, 2, 0, 40);
	EXPECT_GE(r.tracked, 36u);
	EXPECT_EQ(r.flips, 0u); // neither at acquisition nor in the steady phase
	EXPECT_FALSE(r.endedTurned);
	EXPECT_EQ(r.turnedFrames, 0);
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
	const Outcome r = run(Start::EmptyScene, PipelineConfig{}.headingCheckFrames, 8);
	EXPECT_TRUE(r.searchedOnEntry);
	EXPECT_TRUE(r.trackedOnEntry);
	EXPECT_GE(r.tracked, 14u);
	EXPECT_FALSE(r.endedTurned);
}
