// SPDX-License-Identifier: Apache-2.0
// The 1 Hz health record as runFirmware() fills it on the simulated rig (the
// synchronous loop, stage times on the real clock): one camera delivers
// frames after their set closed -- counted as that camera's "late" (and
// "dropped" from those sets), not the other's -- and the record's
// per-stage p50 / p99 come from the loop's stage times, also in the JSON;
// the record names the image that runs (schema version, SHA-256, created).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/model/model.h"

#include "../hal/sim/sim_test_util.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace {

double jsonNumber(const std::string &j, const std::string &key, size_t from = 0)
{
	const size_t at = j.find(key, from);
	return at == std::string::npos ? -1.0 : std::atof(j.c_str() + at + key.size());
}

TEST(StatusRecord, LateFramesPerCameraAndStageTimes)
{
	sim::SimWorld world;
	sim::test::WalkerSource src;
	const common::Rig rig = sim::test::smallRig(2, 96, 72);
	sim::SimConfig sc;
	sc.cameras.resize(2);
	sc.cameras[1].lateFrames = { 5, 6, 7 };
	sc.cameras[1].lateMs = 80.0; // past the set timeout
	ASSERT_TRUE(world.init(rig, sc, &src));
	sim::test::startAll(world);
	hal::MonotonicClock perf;
	firmware::BoardIo io;
	io.trigger = &world.trigger();
	io.cameraCount = 2;
	for (int c = 0; c < 2; ++c) {
		io.cameras[size_t(c)] = &world.camera(c);
		io.cameraNames[size_t(c)] = rig.cameras[size_t(c)].name;
	}
	io.clock = &world.clock();
	io.perfClock = &perf;
	firmware::FirmwareConfig cfg;
	cfg.tracker.model = testing::TempDir() + "/status_record_" + std::to_string(::getpid()) + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), cfg.tracker.model, {}, &why)) << why.message();
	cfg.tracker.particles = 20;
	firmware::RunOptions opts;
	opts.frames = 16;
	std::vector<hal::StatusRecord> recs;
	opts.onStatus = [&](const hal::StatusRecord &r) {
		recs.push_back(r);
	};
	firmware::RunReport rep;
	std::string err;
	// Hold each frame long enough that the 16-set run spans a status period.
	struct Slow final : hal::PoseSink {
		const char *name() const override { return "slow"; }
		Status publish(const hal::PoseMessage &) override
		{
			::usleep(70'000);
			return Status::ok();
		}
	} slow;
	opts.observer = &slow;
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	model::LoadedModel image;
	ASSERT_TRUE(model::loadModel(cfg.tracker.model.c_str(), {}, image, &why)) << why.message();
	::unlink(cfg.tracker.model.c_str());
	ASSERT_GE(recs.size(), 2u) << "a record at the first set and one a second later";
	const hal::StatusRecord &r = recs.back();
	EXPECT_GE(r.frames, 14u);
	// Slots 5-7 come 80 ms late, and the next frame queued behind them
	// (the driver hands buffers out in order): 3 or 4 late frames, each
	// missing from its set.
	EXPECT_GE(r.cameras[1].late, 3u) << "camera 1's frames of slots 5-7 came after their sets closed";
	EXPECT_LE(r.cameras[1].late, 4u);
	EXPECT_EQ(r.cameras[1].dropped, r.cameras[1].late);
	EXPECT_EQ(r.cameras[0].late, 0u);
	EXPECT_EQ(r.cameras[0].dropped, 0u);
	// The second record's period: 14 or so sets, each holding 70 ms of
	// publish (the slow sink) inside the frame time.
	const hal::StageHealth &ev = r.stages[2], &pub = r.stages[4], &frame = r.stages[5];
	std::printf("evidence %.3f/%.3f publish %.3f/%.3f frame %.3f/%.3f ms (p50/p99)\n", double(ev.p50Ms),
		    double(ev.p99Ms), double(pub.p50Ms), double(pub.p99Ms), double(frame.p50Ms), double(frame.p99Ms));
	EXPECT_GT(ev.p50Ms, 0.f);
	EXPECT_GE(pub.p50Ms, 70.f * (1 - 1 / 32.f));
	EXPECT_LT(pub.p50Ms, 200.f);
	EXPECT_GE(frame.p50Ms, pub.p50Ms);
	for (int i = 0; i < hal::StatusRecord::kStages; ++i)
		EXPECT_GE(r.stages[i].p99Ms, r.stages[i].p50Ms) << hal::kStageNames[i];
	// Which image runs: schema version, SHA-256 prefix, creation time.
	const model::ImageInfo &info = image.view().info();
	char id[17];
	for (int i = 0; i < 8; ++i)
		std::snprintf(id + 2 * i, 3, "%02x", info.imageSha256[size_t(i)]);
	EXPECT_EQ(r.modelVersion, info.schemaVersion);
	EXPECT_GT(r.modelVersion, 0u);
	EXPECT_STREQ(r.modelId, id);
	EXPECT_EQ(r.modelCreatedS, info.createdUnixSeconds);
	EXPECT_GT(r.modelCreatedS, 0u);
	char json[hal::kStatusJsonMax];
	ASSERT_GT(hal::formatStatusJson(r, "box", json, sizeof(json)), 0);
	const std::string j = json;
	EXPECT_NEAR(jsonNumber(j, "\"publish\":{\"p50\":"), double(pub.p50Ms), 0.01) << j;
	EXPECT_NEAR(jsonNumber(j, "\"frame\":{\"p50\":"), double(frame.p50Ms), 0.01) << j;
	const size_t cam1 = j.find("\"name\":\"" + std::string(r.cameras[1].name) + "\"");
	ASSERT_NE(cam1, std::string::npos) << j;
	EXPECT_EQ(jsonNumber(j, "\"late\":", cam1), double(r.cameras[1].late)) << j;
	EXPECT_NE(j.find("\"id\":\"" + std::string(id) + "\""), std::string::npos) << j;
}

} // namespace
