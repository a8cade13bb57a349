// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the firmware config YAML (loadFirmwareConfig +
// validateFirmwareConfig, outside input written by installers and users).
#include <cstddef>
#include <cstdint>

#include "config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const std::string path = pirouette::fuzz::writeInput("firmware.yaml", data, size);
	pirouette::firmware::FirmwareConfig cfg;
	std::string err;
	if (pirouette::firmware::loadFirmwareConfig(path, cfg, &err))
		(void)pirouette::firmware::validateFirmwareConfig(cfg, path, &err);
	return 0;
}
