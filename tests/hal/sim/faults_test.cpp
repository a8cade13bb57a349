// SPDX-License-Identifier: Apache-2.0
// Every fault type of the sim config, shown by its effect on the frame stream.
#include <algorithm>
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "sim_test_util.h"

using namespace pirouette;
using namespace pirouette::sim;
using namespace pirouette::sim::test;

namespace {

struct Rec {
	uint64_t trig = 0, seq = 0;
	int64_t mid = 0, deq = 0;
	uint32_t flags = 0;
	double mean = 0;
	size_t maskArea = 0;
};

struct Stream {
	std::vector<std::vector<Rec>> cams;
	std::vector<std::map<uint64_t, int>> errorsAtSlot; // camera -> slot -> errno seen
	std::vector<hal::TriggerEdge> edges;
	const Rec *find(int cam, uint64_t trig) const
	{
		for (const Rec &r : cams[static_cast<size_t>(cam)])
			if (r.trig == trig)
				return &r;
		return nullptr;
	}
};

// Runs the world through `slots` trigger slots, polling every camera each
// virtual millisecond, and records everything that came out.
Stream run(SimWorld &world, uint64_t slots)
{
	Stream s;
	const size_t n = static_cast<size_t>(world.cameraCount());
	s.cams.resize(n);
	s.errorsAtSlot.resize(n);
	const int64_t end = world.slotTimeNs(slots - 1) + 150 * kMs;
	while (world.clock().nowNs() < end) {
		world.clock().advanceNs(kMs);
		for (size_t i = 0; i < n; ++i) {
			SimCamera &cam = world.camera(static_cast<int>(i));
			for (;;) {
				hal::FrameBuffer f;
				const Status st = cam.dequeue(f, 0);
				if (!st) {
					if (st.code() != -EAGAIN && world.nextSlot() > 0 && world.nextSlot() <= slots)
						s.errorsAtSlot[i][world.nextSlot() - 1] = st.code();
					break;
				}
				if (f.triggerSeq >= slots) { // past the window under test
					EXPECT_TRUE(cam.release(f).isOk());
					continue;
				}
				Rec r;
				r.trig = f.triggerSeq;
				r.seq = f.sequence;
				r.mid = f.exposureMidNs;
				r.deq = f.dequeueNs;
				r.flags = f.flags;
				double sum = 0;
				for (size_t k = 0; k < f.bytes; ++k)
					sum += f.data[k];
				r.mean = sum / static_cast<double>(f.bytes);
				if (const uint8_t *m = cam.maskOf(f))
					for (size_t k = 0; k < static_cast<size_t>(f.width) * f.height; ++k)
						r.maskArea += m[k] != 0;
				s.cams[i].push_back(r);
				EXPECT_TRUE(cam.release(f).isOk());
			}
		}
	}
	hal::TriggerEdge e;
	while (world.trigger().waitEdge(e, 0).isOk())
		if (e.seq < slots)
			s.edges.push_back(e);
	return s;
}

SimConfig quiet(int cameras)
{
	SimConfig c;
	c.backgroundFrames = 0;
	c.noiseSigma = 0.0;
	c.cameras.resize(static_cast<size_t>(cameras));
	return c;
}

void initWorld(SimWorld &world, const SimConfig &cfg, SceneSource *src, int cameras = 2, int w = 48, int h = 36)
{
	ASSERT_TRUE(world.init(smallRig(cameras, w, h), cfg, src).isOk());
	startAll(world, hal::PixelFormat::Rgb24, 8);
}

} // namespace

TEST(SimFaults, NoFaultsEveryCameraEveryPulse)
{
	SimWorld world;
	WalkerSource src;
	initWorld(world, quiet(2), &src);
	const Stream s = run(world, 10);
	for (int c = 0; c < 2; ++c) {
		ASSERT_EQ(s.cams[static_cast<size_t>(c)].size(), 10u);
		for (uint64_t k = 0; k < 10; ++k) {
			const Rec &r = s.cams[static_cast<size_t>(c)][k];
			EXPECT_EQ(r.trig, k);
			EXPECT_EQ(r.seq, k);
			EXPECT_EQ(r.flags & hal::kFrameGapBefore, 0u);
			// Default timing: exposure starts at the edge, 8 ms, mid at +4 ms; ready after 6 ms readout.
			EXPECT_EQ(r.mid, world.slotTimeNs(k) + 4 * kMs);
			// (dequeued within the 1 ms poll after it is ready)
			EXPECT_GE(r.deq, world.slotTimeNs(k) + 14 * kMs);
			EXPECT_LT(r.deq, world.slotTimeNs(k) + 15 * kMs);
		}
	}
	ASSERT_EQ(s.edges.size(), 10u);
	for (uint64_t k = 0; k < 10; ++k) {
		EXPECT_EQ(s.edges[k].seq, k);
		EXPECT_EQ(s.edges[k].timestampNs,
			  SimWorld::kFirstSlotNs + static_cast<int64_t>(std::llround(k * 1e9 / 30.0)));
	}
}

TEST(SimFaults, FrameDropsListedAndRandom)
{
	SimWorld world;
	SimConfig cfg = quiet(2);
	cfg.cameras[1].dropFrames = { 3, 4 };
	initWorld(world, cfg, nullptr);
	const Stream s = run(world, 8);
	EXPECT_EQ(s.cams[0].size(), 8u);
	ASSERT_EQ(s.cams[1].size(), 6u);
	EXPECT_EQ(s.find(1, 3), nullptr);
	EXPECT_EQ(s.find(1, 4), nullptr);
	const Rec *after = s.find(1, 5);
	ASSERT_NE(after, nullptr);
	EXPECT_NE(after->flags & hal::kFrameGapBefore, 0u); // the gap is visible...
	EXPECT_EQ(after->seq, 5u);                          // ...as a jump in the sensor's sequence
	EXPECT_EQ(s.find(1, 2)->seq, 2u);
	EXPECT_EQ(s.find(1, 6)->flags & hal::kFrameGapBefore, 0u);
	EXPECT_EQ(world.camera(1).counters().dropped, 2u);

	SimWorld w2;
	SimConfig c2 = quiet(1);
	c2.cameras[0].dropProbability = 0.25;
	initWorld(w2, c2, nullptr, 1, 16, 12);
	const Stream s2 = run(w2, 120);
	const size_t dropped = 120 - s2.cams[0].size();
	EXPECT_GE(dropped, 15u);
	EXPECT_LE(dropped, 45u);
	EXPECT_GE(w2.camera(0).counters().dropped, dropped); // (counts slots after the window too)
}

TEST(SimFaults, LateFrameArrivesLate)
{
	SimWorld world;
	SimConfig cfg = quiet(2);
	cfg.cameras[0].lateFrames = { 5 };
	cfg.cameras[0].lateMs = 45.0;
	initWorld(world, cfg, nullptr);
	const Stream s = run(world, 9);
	ASSERT_EQ(s.cams[0].size(), 9u);
	for (const Rec &r : s.cams[0]) {
		const int64_t latency = r.deq - r.mid;
		if (r.trig == 5)
			EXPECT_GE(latency, 55 * kMs); // 10 ms normal + 45 ms late
		else if (r.trig == 6)
			EXPECT_EQ(r.deq, s.find(0, 5)->deq); // in-order delivery: queued behind the late one
		else
			EXPECT_LT(latency, 12 * kMs) << "slot " << r.trig;
		EXPECT_EQ(r.mid, world.slotTimeNs(r.trig) + 4 * kMs); // the exposure time stays true
	}
	// A frame-set deadline of 50 ms after the edge misses exactly slot 5.
	int missed = 0;
	for (const Rec &r : s.cams[0])
		missed += r.deq > world.slotTimeNs(r.trig) + 50 * kMs;
	EXPECT_EQ(missed, 1);
	EXPECT_EQ(world.camera(0).counters().late, 1u);
}

TEST(SimFaults, CameraDiesAndComesBack)
{
	SimWorld world;
	SimConfig cfg = quiet(2);
	cfg.cameras[1].dead = { 4, 8 };
	initWorld(world, cfg, nullptr);
	const Stream s = run(world, 12);
	EXPECT_EQ(s.cams[0].size(), 12u);
	EXPECT_EQ(s.cams[1].size(), 8u);
	for (uint64_t k = 4; k < 8; ++k) {
		EXPECT_EQ(s.find(1, k), nullptr);
		ASSERT_TRUE(s.errorsAtSlot[1].count(k)) << "slot " << k;
		EXPECT_EQ(s.errorsAtSlot[1].at(k), -ENODEV);
	}
	EXPECT_FALSE(s.errorsAtSlot[1].count(9));
	const Rec *back = s.find(1, 8);
	ASSERT_NE(back, nullptr);
	EXPECT_NE(back->flags & hal::kFrameGapBefore, 0u);
	EXPECT_EQ(world.camera(1).state(), hal::CameraState::Streaming);
	EXPECT_EQ(world.camera(1).counters().deadSlots, 4u);

	// Never coming back: revive_at absent.
	SimWorld w2;
	SimConfig c2 = quiet(1);
	c2.cameras[0].dead = { 2, -1 };
	initWorld(w2, c2, nullptr, 1, 16, 12);
	const Stream s2 = run(w2, 6);
	EXPECT_EQ(s2.cams[0].size(), 2u);
	EXPECT_EQ(w2.camera(0).state(), hal::CameraState::Recovering);
	hal::FrameBuffer f;
	EXPECT_EQ(w2.camera(0).dequeue(f, 10 * kMs).code(), -ENODEV);
}

TEST(SimFaults, MissedTriggerPulse)
{
	SimWorld world;
	SimConfig cfg = quiet(2);
	cfg.missedPulses = { 3 };
	initWorld(world, cfg, nullptr);
	const Stream s = run(world, 6);
	ASSERT_EQ(s.edges.size(), 5u);
	std::vector<uint64_t> seqs;
	for (const auto &e : s.edges)
		seqs.push_back(e.seq);
	EXPECT_EQ(seqs, (std::vector<uint64_t>{ 0, 1, 2, 4, 5 })); // the missed edge shows as a jump
	for (int c = 0; c < 2; ++c) {
		EXPECT_EQ(s.cams[static_cast<size_t>(c)].size(), 5u);
		EXPECT_EQ(s.find(c, 3), nullptr);
		// No pulse, no exposure: the sensor's own counter does not jump.
		EXPECT_EQ(s.find(c, 4)->seq, 3u);
	}
	EXPECT_EQ(world.trigger().missedPulses(), 1u);

	// A free-running camera does not need the pulse.
	SimWorld w2;
	SimConfig c2 = quiet(1);
	c2.missedPulses = { 1 };
	ASSERT_TRUE(w2.init(smallRig(1, 16, 12), c2, nullptr).isOk());
	hal::CameraConfig cc;
	cc.width = 16;
	cc.height = 12;
	cc.trigger = hal::TriggerMode::FreeRun;
	ASSERT_TRUE(w2.camera(0).configure(cc).isOk());
	ASSERT_TRUE(w2.camera(0).start().isOk());
	const Stream s2 = run(w2, 3);
	EXPECT_EQ(s2.cams[0].size(), 3u);
	EXPECT_TRUE(s2.edges.empty()); // trigger never started
}

TEST(SimFaults, ExposureJump)
{
	SimWorld world;
	SimConfig cfg = quiet(1);
	cfg.cameras[0].exposureJumps = { { 5, 1.6 }, { 9, 1.0 } };
	initWorld(world, cfg, nullptr, 1);
	const Stream s = run(world, 12);
	ASSERT_EQ(s.cams[0].size(), 12u);
	const double base = s.cams[0][4].mean;
	for (const Rec &r : s.cams[0]) {
		const bool jumped = r.trig >= 5 && r.trig < 9;
		EXPECT_EQ((r.flags & kSimExposureJump) != 0, jumped) << "slot " << r.trig;
		if (jumped)
			EXPECT_GT(r.mean / base, 1.35) << "slot " << r.trig; // 1.6 before clipping
		else
			EXPECT_NEAR(r.mean / base, 1.0, 1e-9) << "slot " << r.trig;
	}
}

TEST(SimFaults, OccluderHidesSubject)
{
	StaticSource src;
	Skeleton sk = standingPose();
	buildBody(sk, BodyShape(), src.scene);
	SimWorld world;
	SimConfig cfg = quiet(1);
	// Camera 0 of smallRig is at (+3800, 2000, 0): a pillar half way.
	cfg.occluder.active = { 4, 7 };
	const float a[3] = { 1900.f, 0.f, 60.f }, b[3] = { 1900.f, 2200.f, 60.f };
	std::copy(a, a + 3, cfg.occluder.a);
	std::copy(b, b + 3, cfg.occluder.b);
	cfg.occluder.radiusMm = 120.f;
	ASSERT_TRUE(world.init(smallRig(1, 96, 72), cfg, &src).isOk());
	world.setRenderMasks(true);
	startAll(world, hal::PixelFormat::Rgb24, 8);
	const Stream s = run(world, 9);
	ASSERT_EQ(s.cams[0].size(), 9u);
	const size_t clear = s.cams[0][3].maskArea;
	EXPECT_GT(clear, 100u);
	for (const Rec &r : s.cams[0]) {
		const bool occ = r.trig >= 4 && r.trig < 7;
		EXPECT_EQ((r.flags & kSimOccluder) != 0, occ);
		if (occ)
			EXPECT_LT(r.maskArea, clear * 3 / 4) << "slot " << r.trig; // a good part of the subject hidden
		else
			EXPECT_EQ(r.maskArea, clear) << "slot " << r.trig;
	}
}

TEST(SimFaults, NoiseLevelAndBurst)
{
	// Background-only frames: any difference between two frames is noise.
	SimWorld world;
	SimConfig cfg = quiet(2);
	cfg.cameras[1].noiseSigma = 6.0;
	cfg.cameras[0].noiseSigma = 0.0;
	ASSERT_TRUE(world.init(smallRig(2, 48, 36), cfg, nullptr).isOk());
	startAll(world, hal::PixelFormat::Rgb24, 8);
	std::vector<std::vector<std::vector<uint8_t>>> frames(2);
	for (int k = 0; k < 3; ++k) {
		hal::TriggerEdge e;
		ASSERT_TRUE(world.trigger().waitEdge(e, 2000 * kMs).isOk());
		for (int c = 0; c < 2; ++c) {
			hal::FrameBuffer f;
			ASSERT_TRUE(world.camera(c).dequeue(f, 100 * kMs).isOk());
			frames[static_cast<size_t>(c)].emplace_back(f.data, f.data + f.bytes);
			ASSERT_TRUE(world.camera(c).release(f).isOk());
		}
	}
	EXPECT_EQ(frames[0][0], frames[0][1]); // sigma 0: identical frames
	double ss = 0;
	for (size_t i = 0; i < frames[1][0].size(); ++i) {
		const double d = static_cast<double>(frames[1][0][i]) - frames[1][1][i];
		ss += d * d;
	}
	const double sd = std::sqrt(ss / static_cast<double>(frames[1][0].size())) / std::sqrt(2.0);
	EXPECT_NEAR(sd, 6.0, 1.0);

	// A noise burst multiplies the level inside its window.
	SimWorld w2;
	SimConfig c2 = quiet(1);
	c2.noiseSigma = 1.5;
	c2.cameras[0].noiseBurst = { 2, 4 };
	c2.cameras[0].noiseBurstFactor = 4.0;
	ASSERT_TRUE(w2.init(smallRig(1, 48, 36), c2, nullptr).isOk());
	startAll(w2, hal::PixelFormat::Rgb24, 8);
	std::vector<std::vector<uint8_t>> fr;
	for (int k = 0; k < 5; ++k) {
		hal::TriggerEdge e;
		ASSERT_TRUE(w2.trigger().waitEdge(e, 2000 * kMs).isOk());
		hal::FrameBuffer f;
		ASSERT_TRUE(w2.camera(0).dequeue(f, 100 * kMs).isOk());
		fr.emplace_back(f.data, f.data + f.bytes);
		ASSERT_TRUE(w2.camera(0).release(f).isOk());
	}
	auto diffSd = [&](int a, int b) {
		double s2 = 0;
		for (size_t i = 0; i < fr[0].size(); ++i) {
			const double d =
				static_cast<double>(fr[static_cast<size_t>(a)][i]) - fr[static_cast<size_t>(b)][i];
			s2 += d * d;
		}
		return std::sqrt(s2 / static_cast<double>(fr[0].size()) / 2.0);
	};
	EXPECT_NEAR(diffSd(0, 1), 1.5, 0.4);
	EXPECT_NEAR(diffSd(2, 3), 6.0, 1.0);
}

TEST(SimFaults, PerCameraOffsetAndJitter)
{
	SimWorld world;
	SimConfig cfg = quiet(2);
	cfg.cameras[0].offsetUs = 700.0;
	cfg.cameras[1].jitterUs = 100.0;
	initWorld(world, cfg, nullptr, 2, 16, 12);
	const Stream s = run(world, 60);
	ASSERT_EQ(s.cams[0].size(), 60u);
	ASSERT_EQ(s.cams[1].size(), 60u);
	for (const Rec &r : s.cams[0])
		EXPECT_EQ(r.mid - world.slotTimeNs(r.trig), 700'000 + 4 * kMs);
	double sum = 0, sum2 = 0;
	for (const Rec &r : s.cams[1]) {
		const double d = static_cast<double>(r.mid - world.slotTimeNs(r.trig) - 4 * kMs) * 1e-3; // us
		sum += d;
		sum2 += d * d;
	}
	const double mean = sum / 60, sd = std::sqrt(sum2 / 60 - mean * mean);
	EXPECT_NEAR(mean, 0.0, 40.0);
	EXPECT_GT(sd, 60.0);
	EXPECT_LT(sd, 140.0);
}

TEST(SimFaults, IlluminationDrift)
{
	SimWorld world;
	SimConfig cfg = quiet(1);
	cfg.illuminationDrift = 0.2;
	cfg.driftPeriodS = 2.0;
	initWorld(world, cfg, nullptr, 1, 16, 12);
	const Stream s = run(world, 60);
	double lo = 1e9, hi = 0;
	for (const Rec &r : s.cams[0]) {
		lo = std::min(lo, r.mean);
		hi = std::max(hi, r.mean);
	}
	EXPECT_GT(hi / lo, 1.25);
	// Slow: neighbouring frames differ by little.
	for (size_t k = 1; k < s.cams[0].size(); ++k)
		EXPECT_LT(std::abs(s.cams[0][k].mean / s.cams[0][k - 1].mean - 1.0), 0.05);
}

TEST(SimFaults, BackgroundFramesComeFirstAndAreFlagged)
{
	SimWorld world;
	WalkerSource src;
	SimConfig cfg = quiet(1);
	cfg.backgroundFrames = 3;
	ASSERT_TRUE(world.init(smallRig(1, 48, 36), cfg, &src).isOk());
	world.setRenderMasks(true);
	startAll(world, hal::PixelFormat::Rgb24, 8);
	const Stream s = run(world, 5);
	ASSERT_EQ(s.cams[0].size(), 5u);
	for (const Rec &r : s.cams[0]) {
		EXPECT_EQ((r.flags & kSimBackground) != 0, r.trig < 3);
		EXPECT_EQ(r.maskArea == 0, r.trig < 3);
	}
}
