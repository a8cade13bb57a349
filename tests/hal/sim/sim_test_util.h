// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/common/rig.h"
#include "pirouette/sim/figure.h"
#include "pirouette/sim/world.h"

namespace pirouette::sim::test {

// n cameras on a circle of 3.8 m looking at the centre, mild distortion;
// small images keep the tests fast.
inline common::Rig smallRig(int n = 3, int w = 96, int h = 72)
{
	common::Rig rig;
	rig.frameRateHz = 30.0;
	for (int i = 0; i < n; ++i) {
		const double a = 2.0 * M_PI * i / n;
		char name[16];
		snprintf(name, sizeof(name), "c%d", i);
		auto c = common::lookAtCamera(name, { 3800 * std::cos(a), 2000, 3800 * std::sin(a) }, { 0, 950, 0 }, w,
					      h, 62);
		c.distortion << -0.1 - 0.02 * i, 0.02, 0.0005, -0.0005, 0.0;
		rig.cameras.push_back(c);
	}
	return rig;
}

// A fixed set of primitives, shown on every non-background slot.
struct StaticSource : SceneSource {
	Scene scene;
	void sceneAt(uint64_t, int64_t, bool background, Scene &out) override
	{
		if (background)
			return;
		for (int i = 0; i < scene.count; ++i)
			out.add(scene.prims[i]);
	}
};

// The synthetic walker.
struct WalkerSource : SceneSource {
	BodyShape shape;
	void sceneAt(uint64_t, int64_t t, bool background, Scene &out) override
	{
		if (background)
			return;
		Skeleton s = syntheticWalker(static_cast<double>(t - SimWorld::kFirstSlotNs) * 1e-9);
		buildBody(s, shape, out);
	}
};

// Configures and starts the trigger and all cameras of a world.
inline void startAll(SimWorld &world, hal::PixelFormat fmt = hal::PixelFormat::Rgb24, uint32_t buffers = 4)
{
	hal::TriggerConfig tc;
	ASSERT_TRUE(world.trigger().configure(tc).isOk());
	ASSERT_TRUE(world.trigger().start().isOk());
	for (int i = 0; i < world.cameraCount(); ++i) {
		hal::CameraConfig cc;
		cc.width = static_cast<uint32_t>(world.rig().cameras[static_cast<size_t>(i)].imageWidth);
		cc.height = static_cast<uint32_t>(world.rig().cameras[static_cast<size_t>(i)].imageHeight);
		cc.format = fmt;
		cc.bufferCount = buffers;
		ASSERT_TRUE(world.camera(i).configure(cc).isOk());
		ASSERT_TRUE(world.camera(i).start().isOk());
	}
}

inline constexpr int64_t kMs = 1'000'000;

} // namespace pirouette::sim::test
