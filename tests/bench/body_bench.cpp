// SPDX-License-Identifier: Apache-2.0
// Body-model hot paths: the particle filter runs FK once per particle per frame.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "pirouette/body/body.h"

using namespace pirouette::body;

namespace {

template<typename T>
std::vector<Pose<T>> randomPoses(int n)
{
	std::mt19937 rng(1);
	std::uniform_real_distribution<double> u(-1.5, 1.5);
	std::vector<Pose<T>> v(static_cast<size_t>(n));
	for (auto &p : v) {
		for (auto &t : p.theta)
			t = T(u(rng));
		p.root =
			Quat<double>(Eigen::AngleAxisd(u(rng), Vec3<double>(u(rng), 1, u(rng)).normalized())).cast<T>();
		p.rootPos = Vec3<T>(T(u(rng) * 1000), T(900), T(u(rng) * 1000));
	}
	return v;
}

template<typename T>
void BM_ForwardKinematics(benchmark::State &state)
{
	const BodyModelT<T> m = defaultBodyModel().cast<T>();
	const auto poses = randomPoses<T>(1024);
	FkResult<T> out;
	size_t i = 0;
	for (auto _ : state) {
		forwardKinematics(m, poses[i++ & 1023], out);
		benchmark::DoNotOptimize(out.joints[JHead]);
	}
}
BENCHMARK(BM_ForwardKinematics<float>);
BENCHMARK(BM_ForwardKinematics<double>);

void BM_BoneFramesFloat(benchmark::State &state)
{
	const BodyModelF m = defaultBodyModel().cast<float>();
	const auto poses = randomPoses<float>(1024);
	std::array<BoneFrame<float>, kNumSegments> out;
	size_t i = 0;
	for (auto _ : state) {
		boneFrames(m, poses[i++ & 1023], out);
		benchmark::DoNotOptimize(out[RFoot].origin);
	}
}
BENCHMARK(BM_BoneFramesFloat);

void BM_FeaturesAndInverseFloat(benchmark::State &state)
{
	const auto poses = randomPoses<float>(1024);
	std::array<float, kNumFeatures> y;
	Pose<float> next;
	size_t i = 0;
	for (auto _ : state) {
		const size_t k = i++ & 1022;
		computeFeatures<float>(poses[k], poses[k + 1], 30.f, y);
		poseFromFeatures<float>(poses[k], y, 30.f, next);
		benchmark::DoNotOptimize(next.root);
	}
}
BENCHMARK(BM_FeaturesAndInverseFloat);

} // namespace

BENCHMARK_MAIN();
