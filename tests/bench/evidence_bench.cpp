// SPDX-License-Identifier: Apache-2.0
// Speed of the image-evidence stage on a simulated recording of real motion:
// hal/sim (the renderer of `pirouette sim render`) on the 5-camera 320x240
// sim5 rig, CMU 05_02 (dance, 48 frames at 30 Hz), noise 2, soft shadows,
// rendered into memory once (tests/tracker/evidence/sim_rig.h). Benchmarks:
// silhouettes, voxels, blob fit and the whole stage, plus the per-frame time
// distribution (p50/p99/max) over the recording. `evidence_bench --frames=N`
// skips Google Benchmark and runs N whole-stage frames (for
// valgrind --tool=callgrind); it prints the CPU-time distribution too.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "pirouette/evidence/evidence.h"

#include "../tracker/evidence/sim_rig.h"

using namespace pirouette;
using namespace pirouette::evidence;
using namespace pirouette::evidence::testing;

namespace {
// --shadows-everywhere: shadow band on every pixel, no texture test (the
// silhouette test before the floor region), for a before/after time.
bool gShadowsEverywhere = false;
} // namespace

namespace {

constexpr int kCandidates = 3;

struct Fixture {
	SimOptions options;
	std::unique_ptr<SimRig> sim;
	AppearanceModel model;
	std::vector<SimFrame> learn;  // empty scene
	std::vector<SimFrame> frames; // subject
	std::vector<std::array<BlobMixture, kCandidates>> cands;
	int cameras = 0;

	Fixture()
	{
		options.firstFrame = 3;
		sim = std::make_unique<SimRig>(options);
		cameras = sim->rig().cameraCount();
		const int n = sim->motionFrames() - options.firstFrame;
		VoxelCarver probe;
		if (!probe.init(sim->rig(), VoxelConfig{}).isOk())
			std::abort();
		VoxelSet grid;
		probe.initOutput(grid);
		const common::Rig &rig = sim->rig();
		const float f = VoxelConfig{}.finestMm;
		const int nx = int(std::lround((rig.volume.maxMm[0] - rig.volume.minMm[0]) / f));
		const int ny = int(std::lround((rig.volume.maxMm[1] - rig.volume.minMm[1]) / f));
		const int nz = int(std::lround((rig.volume.maxMm[2] - rig.volume.minMm[2]) / f));
		if (!model.init(subjectShapes(sim->motion(), grid.originMm, f, nx, ny, nz, 0, 0.05f), kSimBones).isOk())
			std::abort();
		learn.resize(size_t(options.backgroundFrames));
		for (SimFrame &l : learn)
			sim->next(l);
		frames.resize(size_t(n));
		for (SimFrame &s : frames) {
			sim->next(s);
			// Candidates: the last tracked pose and two "VLMM predictions".
			std::array<BlobMixture, kCandidates> c;
			for (int k = 0; k < kCandidates; k++) {
				BoneFrame bones[kSimBones];
				sim->motion().bones(s.motionFrame - 1 - k, bones);
				model.generate(bones, c[size_t(k)]);
			}
			cands.push_back(c);
		}
	}

	std::span<const ImageView> views(const SimFrame &f) const { return { f.views.data(), size_t(cameras) }; }

	std::unique_ptr<EvidenceStage> makeStage() const
	{
		auto stage = std::make_unique<EvidenceStage>();
		EvidenceConfig cfg;
		cfg.silhouette.learnFrames = int(learn.size());
		if (gShadowsEverywhere) { // the silhouette test without the floor region and texture test
			cfg.silhouette.shadowMarginMm = -1.f;
			cfg.silhouette.textureRadius = 0;
		}
		if (!stage->init(sim->rig(), model.blobCount(), cfg).isOk())
			std::abort();
		EvidenceOutput out;
		for (const SimFrame &l : learn)
			(void)stage->step(views(l), {}, out);
		return stage;
	}
};

Fixture &fixture()
{
	static Fixture f;
	return f;
}

double cpuMs()
{
	timespec t;
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
	return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

void BM_Silhouettes5(benchmark::State &state)
{
	Fixture &fx = fixture();
	std::vector<BackgroundModel> bg(size_t(fx.cameras));
	std::vector<uint8_t> mask(320 * 240);
	SilhouetteConfig cfg;
	cfg.learnFrames = int(fx.learn.size());
	for (int c = 0; c < fx.cameras; c++) {
		(void)bg[size_t(c)].init(320, 240, cfg);
		for (const SimFrame &l : fx.learn)
			bg[size_t(c)].step(l.views[size_t(c)], mask.data());
	}
	size_t f = 0;
	for (auto _ : state) {
		for (int c = 0; c < fx.cameras; c++)
			benchmark::DoNotOptimize(bg[size_t(c)].step(fx.frames[f].views[size_t(c)], mask.data()));
		f = (f + 1) % fx.frames.size();
	}
}
BENCHMARK(BM_Silhouettes5)->Unit(benchmark::kMillisecond);

// Voxels from the renderer's true masks (the silhouettes' own cost is above).
void BM_Voxels5(benchmark::State &state)
{
	Fixture &fx = fixture();
	VoxelCarver carver;
	if (!carver.init(fx.sim->rig(), VoxelConfig{}).isOk())
		std::abort();
	VoxelSet set;
	carver.initOutput(set);
	size_t f = 0;
	double voxels = 0, points = 0;
	for (auto _ : state) {
		const uint8_t *masks[kMaxCameras] = {};
		for (int c = 0; c < fx.cameras; c++)
			masks[c] = fx.frames[f].trueMask[size_t(c)].data();
		(void)carver.step({ masks, size_t(fx.cameras) }, fx.views(fx.frames[f]), set);
		voxels += set.count;
		points += set.fit.count;
		f = (f + 1) % fx.frames.size();
	}
	state.counters["voxels"] = voxels / double(state.iterations());
	state.counters["fit_points"] = points / double(state.iterations());
}
BENCHMARK(BM_Voxels5)->Unit(benchmark::kMillisecond);

void BM_Fit(benchmark::State &state)
{
	Fixture &fx = fixture();
	const int candidates = int(state.range(0));
	VoxelCarver carver;
	(void)carver.init(fx.sim->rig(), VoxelConfig{});
	std::vector<VoxelSet> sets(fx.frames.size());
	for (size_t f = 0; f < fx.frames.size(); f++) {
		carver.initOutput(sets[f]);
		const uint8_t *masks[kMaxCameras] = {};
		for (int c = 0; c < fx.cameras; c++)
			masks[c] = fx.frames[f].trueMask[size_t(c)].data();
		(void)carver.step({ masks, size_t(fx.cameras) }, fx.views(fx.frames[f]), sets[f]);
	}
	BlobFitter fitter;
	(void)fitter.init(sets[0].fit.capacity, FitConfig{});
	FitResult r;
	size_t f = 0;
	for (auto _ : state) {
		(void)fitter.fit(sets[f].fit, { fx.cands[f].data(), size_t(candidates) }, r);
		benchmark::DoNotOptimize(r.quality);
		f = (f + 1) % fx.frames.size();
	}
}
BENCHMARK(BM_Fit)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

// The whole stage per frame set: 5 silhouettes + voxels + fit.
void BM_WholeStage(benchmark::State &state)
{
	Fixture &fx = fixture();
	const int candidates = int(state.range(0));
	std::unique_ptr<EvidenceStage> stage = fx.makeStage();
	EvidenceOutput out;
	std::vector<double> ms;
	ms.reserve(1 << 16);
	size_t f = 0;
	int tracking = 0;
	for (auto _ : state) {
		const double t0 = cpuMs();
		(void)stage->step(fx.views(fx.frames[f]), { fx.cands[f].data(), size_t(candidates) }, out);
		if (ms.size() < ms.capacity())
			ms.push_back(cpuMs() - t0);
		tracking += out.state == EvidenceState::Tracking;
		f = (f + 1) % fx.frames.size();
	}
	std::sort(ms.begin(), ms.end());
	if (!ms.empty()) {
		state.counters["cpu_p50_ms"] = ms[ms.size() / 2];
		state.counters["cpu_p99_ms"] = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
		state.counters["cpu_max_ms"] = ms.back();
	}
	state.counters["tracking"] = double(tracking) / double(state.iterations());
}
BENCHMARK(BM_WholeStage)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

int runFrames(int n)
{
	Fixture &fx = fixture();
	std::unique_ptr<EvidenceStage> stage = fx.makeStage();
	EvidenceOutput out;
	std::vector<double> wall, cpu;
	int tracking = 0;
	for (int i = 0; i < n; i++) {
		const size_t f = size_t(i) % fx.frames.size();
		const auto t0 = std::chrono::steady_clock::now();
		const double c0 = cpuMs();
		(void)stage->step(fx.views(fx.frames[f]), { fx.cands[f].data(), kCandidates }, out);
		cpu.push_back(cpuMs() - c0);
		wall.push_back(
			std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
		tracking += out.state == EvidenceState::Tracking;
		if (i < 3)
			std::printf(
				"frame %d: %.3f ms CPU, %d voxels, %d fit points, %u cells, %u camera tests, quality %.3f\n",
				i, cpu.back(), out.voxels, out.fitPoints, stage->carver().stats().cellsTested,
				stage->carver().stats().cameraTests, double(out.fit.quality));
	}
	auto pct = [](std::vector<double> &v, int p) {
		std::sort(v.begin(), v.end());
		return v[std::min(v.size() - 1, v.size() * size_t(p) / 100)];
	};
	const double c50 = pct(cpu, 50), c99 = pct(cpu, 99), w50 = pct(wall, 50), w99 = pct(wall, 99);
	std::printf(
		"%d frames (%d candidates), %zu distinct: CPU p50 %.3f ms, p99 %.3f ms, max %.3f ms; wall p50 %.3f ms, p99 %.3f ms; tracking %d\n",
		n, kCandidates, fx.frames.size(), c50, c99, cpu.back(), w50, w99, tracking);
	return 0;
}

} // namespace

int main(int argc, char **argv)
{
	for (int i = 1; i < argc; i++)
		if (std::strcmp(argv[i], "--shadows-everywhere") == 0)
			gShadowsEverywhere = true;
	for (int i = 1; i < argc; i++)
		if (std::strncmp(argv[i], "--frames=", 9) == 0)
			return runFrames(std::max(1, std::atoi(argv[i] + 9)));
	benchmark::Initialize(&argc, argv);
	if (benchmark::ReportUnrecognizedArguments(argc, argv))
		return 1;
	benchmark::RunSpecifiedBenchmarks();
	benchmark::Shutdown();
	return 0;
}
