// SPDX-License-Identifier: Apache-2.0
#include <cmath>
#include <cstdio>

#include "pirouette/hal/status.h"

namespace pirouette::hal {

const char *const kStageNames[StatusRecord::kStages] = {
	"acquire", "predict", "evidence", "update", "publish", "frame"
};

const char *boxStateName(BoxState s)
{
	switch (s) {
	case BoxState::Starting:
		return "starting";
	case BoxState::LearningBackground:
		return "learning_background";
	case BoxState::Tracking:
		return "tracking";
	case BoxState::Lost:
		return "lost";
	case BoxState::NoTrigger:
		return "no_trigger";
	case BoxState::Degraded:
		return "degraded";
	case BoxState::Stopping:
		return "stopping";
	}
	return "unknown";
}

const char *deviceStateName(DeviceState s)
{
	switch (s) {
	case DeviceState::Ok:
		return "ok";
	case DeviceState::Reconnecting:
		return "reconnecting";
	case DeviceState::Disabled:
		return "disabled";
	}
	return "unknown";
}

namespace {

// Appends with snprintf; remembers overflow.
struct Out {
	char *p;
	int n, len = 0;
	bool over = false;
	// Literal text (no arguments): written through "%s", so a text is never
	// a format (clang's -Wformat-security).
	void put(const char *text) { put("%s", text); }
	template<typename A0, typename... A>
	void put(const char *fmt, A0 a0, A... a)
	{
		if (over)
			return;
		const int w = std::snprintf(p + len, static_cast<size_t>(n - len), fmt, a0, a...);
		if (w < 0 || w >= n - len)
			over = true;
		else
			len += w;
	}
	// JSON has no NaN/Inf: a number that is not finite is written as null.
	void num(const char *key, double v, const char *sep = ",")
	{
		if (std::isfinite(v))
			put("\"%s\":%.3f%s", key, v, sep);
		else
			put("\"%s\":null%s", key, sep);
	}
	// A string from the box's own names: only printable ASCII, quotes and
	// backslashes escaped.
	void str(const char *key, const char *s, const char *sep = ",")
	{
		put("\"%s\":\"", key);
		for (const char *c = s; *c; ++c) {
			const unsigned char u = static_cast<unsigned char>(*c);
			if (u == '"' || u == '\\')
				put("\\%c", *c);
			else if (u >= 0x20 && u < 0x7f)
				put("%c", *c);
			else
				put("\\u%04x", u);
		}
		put("\"%s", sep);
	}
};

} // namespace

int formatStatusJson(const StatusRecord &r, const char *boxId, char *out, int n)
{
	if (n <= 0)
		return -1;
	Out o{ out, n };
	o.put("{");
	o.str("box", boxId);
	o.str("state", boxStateName(r.state));
	o.put("\"uptime_s\":%llu,", static_cast<unsigned long long>(r.uptimeS));
	o.num("fps", r.fps);
	o.put("\"frames\":%llu,\"deadline_misses\":%llu,\"skipped_trigger_slots\":%llu,\"dropped_sets\":%llu,"
	      "\"lost_frames\":%llu,",
	      static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.deadlineMisses),
	      static_cast<unsigned long long>(r.skippedTriggerSlots), static_cast<unsigned long long>(r.droppedSets),
	      static_cast<unsigned long long>(r.lostFrames));
	o.put("\"stages_ms\":{");
	for (int i = 0; i < StatusRecord::kStages; ++i) {
		o.put("\"%s\":{", kStageNames[i]);
		o.num("p50", r.stages[i].p50Ms);
		o.num("p99", r.stages[i].p99Ms, "");
		o.put(i + 1 < StatusRecord::kStages ? "}," : "}");
	}
	o.put("},\"cameras\":[");
	const int cams = r.cameraCount > StatusRecord::kMaxCameras ? StatusRecord::kMaxCameras : r.cameraCount;
	for (int i = 0; i < cams; ++i) {
		const CameraHealth &c = r.cameras[i];
		o.put("{");
		o.str("name", c.name);
		o.put("\"present\":%s,\"device\":\"%s\",\"reconnects\":%llu,\"delivered\":%llu,\"dropped\":%llu,"
		      "\"late\":%llu}%s",
		      c.present ? "true" : "false", deviceStateName(c.device),
		      static_cast<unsigned long long>(c.reconnects), static_cast<unsigned long long>(c.delivered),
		      static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(c.late),
		      i + 1 < cams ? "," : "");
	}
	static const char *const kCan[] = { "ok", "error_passive", "bus_off", "absent", "down" };
	o.put("],\"trigger\":\"%s\",\"can\":{\"state\":\"%s\",\"drops\":%llu},\"sink_errors\":%llu,",
	      deviceStateName(r.trigger), kCan[r.canState > 4 ? 3 : r.canState],
	      static_cast<unsigned long long>(r.canDrops), static_cast<unsigned long long>(r.sinkErrors));
	const char slot[2] = { r.modelSlot, 0 };
	o.put("\"model\":{");
	o.str("slot", slot);
	static const char *const kModel[] = { "ok", "trial", "fallback" };
	o.put("\"version\":%u,", r.modelVersion);
	char id[sizeof(r.modelId)];
	std::snprintf(id, sizeof(id), "%s", r.modelId);
	o.str("id", id);
	o.put("\"created\":%llu,\"signature\":\"%s\",\"state\":\"%s\"}}",
	      static_cast<unsigned long long>(r.modelCreatedS), r.signatureState == 1 ? "verified" : "unchecked",
	      kModel[r.modelState > 2 ? 0 : r.modelState]);
	return o.over ? -1 : o.len;
}

} // namespace pirouette::hal
