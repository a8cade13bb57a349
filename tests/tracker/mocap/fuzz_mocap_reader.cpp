// SPDX-License-Identifier: Apache-2.0
// libFuzzer entry point for the mocap readers (clang, -DPIROUETTE_FUZZ=ON).
// Byte 0 picks the reader: 0 BVH, 1 AMC (with the 16.asf test skeleton),
// 2 ASF (with a one-frame AMC). Anything but ParseError escaping is a bug,
// as is any sanitizer report.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pirouette/mocap/mocap.h"

#include "test_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static const std::string asf = readText(dataPath("16.asf"));
	static const std::string amc1 = [] {
		const std::string amc = readText(dataPath("16_15_120.amc"));
		return amc.substr(0, amc.find("\n2\r\n") + 1);
	}();
	if (size < 1)
		return 0;
	const std::string text(reinterpret_cast<const char *>(data + 1), size - 1);
	pirouette::mocap::LoadOptions opt;
	opt.maxFrames = 10000; // keep each run fast
	try {
		switch (data[0] % 3) {
		case 0:
			pirouette::mocap::parseBvh(text, "fuzz.bvh", opt);
			break;
		case 1:
			pirouette::mocap::parseAsfAmc(asf, "16.asf", text, "fuzz.amc", opt);
			break;
		default:
			pirouette::mocap::parseAsfAmc(text, "fuzz.asf", amc1, "1.amc", opt);
			break;
		}
	} catch (const pirouette::mocap::ParseError &) {
	}
	return 0;
}
