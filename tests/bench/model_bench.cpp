// SPDX-License-Identifier: Apache-2.0
// Boot-time cost of the model image: full validation (container checksums,
// SHA-256, schema checks) of a realistically sized model, and the raw
// CRC32C / SHA-256 throughput behind it.

#include <cstdlib>
#include <cstring>
#include <vector>

#include <benchmark/benchmark.h>

#include "pirouette/image/image.h"
#include "pirouette/model/model.h"

using namespace pirouette;

namespace {

// M = 256 pseudo-points, K = 32 prototypes, Q = 512 PFSA states.
const image::ImageBuffer &realisticImage()
{
	static const image::ImageBuffer img = [] {
		model::ModelData m = model::exampleModel(256);
		const int K = 32, Q = 512, A = 4;
		m.protoWeights = Eigen::VectorXf::Constant(K, 1.0f / K);
		m.protoMeans = Eigen::MatrixXf::Zero(K, A);
		m.protoCovs.assign(K, Eigen::MatrixXf::Identity(A, A));
		m.tau.resize(Q, K);
		for (int s = 0; s < Q; ++s)
			for (int k = 0; k < K; ++k)
				m.tau(s, k) = (s * K + k) % Q;
		m.gamma = Eigen::MatrixXf::Constant(Q, K, 1.0f / K);
		m.initial = Eigen::VectorXf::Constant(Q, 1.0f / Q);
		image::ImageBuffer out;
		image::Diagnostic why;
		if (!model::encodeModelImage(m, {}, out, &why))
			abort();
		return out;
	}();
	return img;
}

void BM_ParseModel(benchmark::State &state)
{
	const auto &img = realisticImage();
	for (auto _ : state) {
		model::ModelView v;
		benchmark::DoNotOptimize(model::parseModel(img, {}, v).isOk());
	}
	state.counters["image_bytes"] = double(img.size());
	state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(img.size()));
}
BENCHMARK(BM_ParseModel)->Unit(benchmark::kMillisecond);

void BM_Crc32c(benchmark::State &state)
{
	std::vector<uint8_t> buf(1 << 20, 0x5a);
	for (auto _ : state)
		benchmark::DoNotOptimize(image::crc32c(buf.data(), buf.size()));
	state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(buf.size()));
}
BENCHMARK(BM_Crc32c)->Unit(benchmark::kMicrosecond);

void BM_Sha256(benchmark::State &state)
{
	std::vector<uint8_t> buf(1 << 20, 0x5a);
	for (auto _ : state)
		benchmark::DoNotOptimize(image::sha256(buf.data(), buf.size()));
	state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(buf.size()));
}
BENCHMARK(BM_Sha256)->Unit(benchmark::kMicrosecond);

} // namespace

BENCHMARK_MAIN();
