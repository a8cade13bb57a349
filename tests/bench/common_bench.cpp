// SPDX-License-Identifier: Apache-2.0
// Harness check and two hot-path basics: a filtered-out PLOG (the common case in
// the frame loop) and making/returning a Result<T>.
#include <benchmark/benchmark.h>

#include "pirouette/common/log.h"
#include "pirouette/common/status.h"

namespace {

using pirouette::log::Level;

void plogFiltered(benchmark::State &state)
{
	pirouette::log::setAllLevels(Level::Error);
	int i = 0;
	for (auto _ : state) {
		PLOG(Loop, Debug, "frame %d", i);
		benchmark::DoNotOptimize(++i);
	}
}
BENCHMARK(plogFiltered);

void statusPropagation(benchmark::State &state)
{
	int i = 0;
	for (auto _ : state) {
		pirouette::Result<int> r = (++i & 1)
						   ? pirouette::Result<int>(i)
						   : pirouette::Result<int>(pirouette::Status::error(-EAGAIN, "again"));
		benchmark::DoNotOptimize(r);
	}
}
BENCHMARK(statusPropagation);

} // namespace

BENCHMARK_MAIN();
