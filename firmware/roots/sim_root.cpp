// SPDX-License-Identifier: Apache-2.0
#include "roots/sim_root.h"

#include "pirouette/sim/config.h"
#include "pirouette/sim/figure.h"

namespace pirouette::firmware {

void WalkerScene::sceneAt(uint64_t slot, int64_t, bool background, sim::Scene &scene)
{
	if (background)
		return;
	sim::Skeleton s = sim::syntheticWalker(double(slot) / rateHz);
	sim::buildBody(s, sim::BodyShape{}, scene);
}

Status SimRoot::build(const std::string &rigPath, const std::string &simConfigPath, uint64_t seed, std::string *error)
{
	if (Status s = common::loadRig(rigPath, rig, error); !s)
		return s;
	sim::SimConfig sc;
	if (!simConfigPath.empty())
		if (Status s = sim::loadSimConfig(simConfigPath, rig.cameraCount(), sc, error); !s)
			return s;
	sc.seed = seed;
	walker.rateHz = rig.frameRateHz;
	if (Status s = world.init(rig, sc, &walker); !s) {
		if (error)
			*error = std::string("sim world: ") + s.message();
		return s;
	}
	cameraCount = world.cameraCount();
	if (cameraCount > kMaxCameras)
		return Status::error(-EINVAL, "sim root: too many cameras");
	for (int c = 0; c < cameraCount; ++c) {
		hal::CameraConfig cc;
		cc.width = uint32_t(rig.cameras[size_t(c)].imageWidth);
		cc.height = uint32_t(rig.cameras[size_t(c)].imageHeight);
		if (Status s = world.camera(c).configure(cc); !s)
			return s;
		if (Status s = world.camera(c).start(); !s)
			return s;
		cameras[size_t(c)] = &world.camera(c);
	}
	if (Status s = world.trigger().configure(hal::TriggerConfig{}); !s)
		return s;
	if (Status s = world.trigger().start(); !s)
		return s;
	// The first trigger slot fires at 1 s of virtual time.
	world.clock().sleepUntilNs(sim::SimWorld::kFirstSlotNs - 1'000'000);
	return Status::ok();
}

} // namespace pirouette::firmware
