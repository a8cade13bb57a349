// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: the rig YAML (common::loadRig, outside input from
// calibration tools). Refusals are fine; a crash, sanitizer report or an
// exception escaping is a bug. An accepted rig is projected through, so
// values that pass validation but overflow float maths show up under UBSan.
#include <cstddef>
#include <cstdint>

#include "pirouette/common/rig.h"

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const std::string path = pirouette::fuzz::writeInput("rig.yaml", data, size);
	pirouette::common::Rig rig;
	std::string err;
	if (!pirouette::common::loadRig(path, rig, &err))
		return 0;
	for (const auto &c : rig.cameras) {
		const pirouette::common::Projector p = c.projector();
		Eigen::Vector2d px;
		(void)c.project(Eigen::Vector3d(100, 900, -200), px);
		float u, v;
		(void)p.project(100.f, 900.f, -200.f, u, v);
		(void)c.pixelRayWorld(Eigen::Vector2d(c.imageWidth / 2.0, c.imageHeight / 2.0));
	}
	return 0;
}
