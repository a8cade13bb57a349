// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the triggers of the virtual backends (hal/replay, hal/sim) share: the
// lifecycle and its guard (configure() while stopped, start() after a
// configure(), waitEdge() while running). Each backend adds where its edges
// come from.

#include <cerrno>

#include "pirouette/hal/trigger.h"

namespace pirouette::hal {

class VirtualTrigger : public Trigger
{
public:
	// -EBUSY while running; else what onConfigure() says.
	Status configure(const TriggerConfig &config) final
	{
		if (running_)
			return Status::error(-EBUSY, "virtual trigger: configure while running");
		if (Status s = onConfigure(config); !s)
			return s;
		configured_ = true;
		return Status::ok();
	}
	// -EINVAL before a configure(); onStart() runs before the trigger counts
	// as running.
	Status start() final
	{
		if (!configured_)
			return Status::error(-EINVAL, "virtual trigger: start before configure");
		onStart();
		running_ = true;
		return Status::ok();
	}
	Status stop() final
	{
		running_ = false;
		onStop();
		return Status::ok();
	}
	// -EINVAL while stopped; else the backend's next edge (-EAGAIN on timeout).
	Status waitEdge(TriggerEdge &out, int64_t timeoutNs) final
	{
		if (!running_)
			return Status::error(-EINVAL, "virtual trigger: waitEdge while stopped");
		return nextEdge(out, timeoutNs);
	}
	bool running() const { return running_; }

protected:
	virtual Status onConfigure(const TriggerConfig &) { return Status::ok(); }
	virtual void onStart() {}
	virtual void onStop() {}
	virtual Status nextEdge(TriggerEdge &out, int64_t timeoutNs) = 0;

	bool configured_ = false;
	bool running_ = false;
};

} // namespace pirouette::hal
