// SPDX-License-Identifier: Apache-2.0
// Simulated rig throughput: full frame sets (render 5 cameras at 320x240,
// deliver through the HAL) and the float projector. The real-time factor of
// docs/simulator.md is `realtime_factor` of BM_SimFrameSet (frame sets per second
// of CPU time / the rig's 30 Hz). Single-threaded: one core.
#include <string>

#include <benchmark/benchmark.h>

#include "pirouette/common/rig.h"
#include "pirouette/sim/figure.h"
#include "pirouette/sim/world.h"

using namespace pirouette;

namespace {

struct Walker : sim::SceneSource {
	void sceneAt(uint64_t, int64_t t, bool bg, sim::Scene &s) override
	{
		if (bg)
			return;
		sim::Skeleton sk = sim::syntheticWalker(static_cast<double>(t - sim::SimWorld::kFirstSlotNs) * 1e-9);
		sim::buildBody(sk, sim::BodyShape(), s);
	}
};

common::Rig loadSim5()
{
	common::Rig rig;
	std::string err;
	if (!common::loadRig(std::string(PIROUETTE_SOURCE_DIR) + "/config/rigs/sim5.yaml", rig, &err)) {
		fprintf(stderr, "%s\n", err.c_str());
		std::abort();
	}
	return rig;
}

void frameSets(benchmark::State &state, bool subject, bool shadows, double noise)
{
	const common::Rig rig = loadSim5();
	sim::SimConfig cfg;
	cfg.backgroundFrames = 0;
	cfg.shadows = shadows;
	cfg.noiseSigma = noise;
	Walker walker;
	sim::SimWorld world;
	if (!world.init(rig, cfg, subject ? &walker : nullptr)) {
		state.SkipWithError("sim init");
		return;
	}
	hal::TriggerConfig tc;
	(void)world.trigger().configure(tc);
	(void)world.trigger().start();
	for (int i = 0; i < world.cameraCount(); ++i) {
		hal::CameraConfig cc;
		(void)world.camera(i).configure(cc);
		(void)world.camera(i).start();
	}
	uint64_t sum = 0;
	for (auto _ : state) {
		hal::TriggerEdge e;
		if (!world.trigger().waitEdge(e, 2'000'000'000)) {
			state.SkipWithError("no edge");
			break;
		}
		for (int i = 0; i < world.cameraCount(); ++i) {
			hal::FrameBuffer f;
			if (!world.camera(i).dequeue(f, 100'000'000)) {
				state.SkipWithError("no frame");
				return;
			}
			sum += f.data[f.bytes / 2];
			(void)world.camera(i).release(f);
		}
	}
	benchmark::DoNotOptimize(sum);
	state.counters["sets_per_s"] =
		benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
	state.counters["realtime_factor"] = benchmark::Counter(
		static_cast<double>(state.iterations()) / rig.frameRateHz, benchmark::Counter::kIsRate);
}

void BM_SimFrameSet(benchmark::State &state) { frameSets(state, true, true, 2.0); }
void BM_SimFrameSetNoShadowNoNoise(benchmark::State &state) { frameSets(state, true, false, 0.0); }
void BM_SimFrameSetEmptyScene(benchmark::State &state) { frameSets(state, false, true, 2.0); }

void BM_ProjectorPoints(benchmark::State &state)
{
	const common::Rig rig = loadSim5();
	const common::Projector p = rig.cameras[0].projector();
	float x = -1000.f, acc = 0.f;
	for (auto _ : state) {
		float u, v;
		for (int i = 0; i < 1024; ++i) {
			if (p.project(x + static_cast<float>(i), 900.f, 100.f, u, v))
				acc += u + v;
		}
		benchmark::DoNotOptimize(acc);
	}
	state.SetItemsProcessed(state.iterations() * 1024);
}

// World init: per-pixel ray tables and the room texture for 5 cameras.
void BM_SimWorldInit(benchmark::State &state)
{
	const common::Rig rig = loadSim5();
	sim::SimConfig cfg;
	for (auto _ : state) {
		sim::SimWorld world;
		benchmark::DoNotOptimize(world.init(rig, cfg, nullptr).isOk());
	}
}

} // namespace

BENCHMARK(BM_SimWorldInit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimFrameSet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimFrameSetNoShadowNoNoise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimFrameSetEmptyScene)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProjectorPoints);
BENCHMARK_MAIN();
