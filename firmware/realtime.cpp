// SPDX-License-Identifier: Apache-2.0
#include "realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace pirouette::firmware {

void RealtimeReport::add(const char *what, bool ok, const char *detail)
{
	const size_t i = n_.fetch_add(1);
	if (i >= kMaxSteps)
		return;
	snprintf(slots_[i].what, sizeof(slots_[i].what), "%s", what);
	snprintf(slots_[i].detail, sizeof(slots_[i].detail), "%s", detail);
	slots_[i].ok = ok;
}

std::vector<RealtimeStep> RealtimeReport::steps() const
{
	std::vector<RealtimeStep> out;
	const size_t n = std::min(n_.load(), kMaxSteps);
	for (size_t i = 0; i < n; ++i)
		out.push_back({ slots_[i].what, slots_[i].ok, slots_[i].detail });
	return out;
}

size_t RealtimeReport::failed() const
{
	size_t f = 0;
	const size_t n = std::min(n_.load(), kMaxSteps);
	for (size_t i = 0; i < n; ++i)
		f += slots_[i].ok ? 0 : 1;
	return f;
}

void applyProcessRealtime(const RealtimeSettings &s, RealtimeReport &report)
{
	if (!s.lockMemory)
		return;
	if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
		report.add("mlockall", true, "current and future pages locked");
	else {
		char b[128];
		snprintf(b, sizeof(b), "%s (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK); pages may be swapped",
			 strerror(errno));
		report.add("mlockall", false, b);
	}
}

namespace {

// Touches `bytes` of this thread's stack below the current frame, so the
// pages are mapped (and, after mlockall, locked) before the loop runs.
__attribute__((noinline)) void prefault(size_t bytes)
{
	constexpr size_t kChunk = 4096;
	unsigned char buf[kChunk];
	buf[0] = 0;
	buf[kChunk - 1] = 0;
	asm volatile("" : : "r"(buf) : "memory"); // the writes happen
	if (bytes > kChunk)
		prefault(bytes - kChunk);
	asm volatile("" : : "r"(buf) : "memory"); // after the call: not a tail call, one frame per level
}

} // namespace

void applyThreadRealtime(const char *thread, const ThreadRealtime &t, size_t prefaultStackBytes, RealtimeReport &report)
{
	char what[64], b[128];
	if (t.cpu >= 0) {
		cpu_set_t set;
		CPU_ZERO(&set);
		CPU_SET(t.cpu, &set);
		const int r = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
		snprintf(what, sizeof(what), "%s thread: CPU %d", thread, t.cpu);
		snprintf(b, sizeof(b), "%s", r == 0 ? "pinned" : strerror(r));
		report.add(what, r == 0, b);
	}
	if (t.priority > 0) {
		sched_param p{};
		p.sched_priority = t.priority;
		const int r = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
		snprintf(what, sizeof(what), "%s thread: SCHED_FIFO %d", thread, t.priority);
		if (r == 0)
			snprintf(b, sizeof(b), "set");
		else
			snprintf(b, sizeof(b), "%s (needs CAP_SYS_NICE or an RLIMIT_RTPRIO of %d); runs SCHED_OTHER",
				 strerror(r), t.priority);
		report.add(what, r == 0, b);
	}
	if (prefaultStackBytes > 0) {
		prefault(prefaultStackBytes);
		snprintf(what, sizeof(what), "%s thread: stack", thread);
		snprintf(b, sizeof(b), "%zu KiB pre-faulted", prefaultStackBytes / 1024);
		report.add(what, true, b);
	}
}

} // namespace pirouette::firmware
