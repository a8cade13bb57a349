// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the training config YAML (learn::loadTrainConfig). Its
// contract: ConfigError naming file and field; anything else escaping (a
// cv::Exception, std::out_of_range, ...) is a bug, as is a sanitizer report.
#include <cstddef>
#include <cstdint>

#include "pirouette/learn/pipeline.h"

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const std::string path = pirouette::fuzz::writeInput("train.yaml", data, size);
	try {
		(void)pirouette::learn::loadTrainConfig(path);
	} catch (const pirouette::learn::ConfigError &) {
	}
	return 0;
}
