// SPDX-License-Identifier: Apache-2.0
#pragma once

// Real-time setup of the box from the firmware config (`realtime:`):
// SCHED_FIFO priority and CPU affinity per LoopRunner thread, mlockall, and
// pre-faulted stacks. Every step is reported; a step the system does not
// permit (no CAP_SYS_NICE / RLIMIT_RTPRIO, RLIMIT_MEMLOCK, a CPU that is not
// there) is a warning in the report, never an exit: the run goes on at the
// default policy.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pirouette::firmware {

struct ThreadRealtime {
	int priority = 0; // SCHED_FIFO 1..99; 0 = leave SCHED_OTHER
	int cpu = -1;     // pin to this CPU; -1 = any
};

struct RealtimeSettings {
	bool enabled = false;                   // off: nothing is changed (tools, tests, the host)
	bool lockMemory = true;                 // mlockall(MCL_CURRENT | MCL_FUTURE)
	size_t prefaultStackBytes = 256 * 1024; // touched at thread start so no page fault comes later
	ThreadRealtime trigger{ 80, -1 }, acquire{ 70, -1 }, process{ 60, -1 };
};

// One step's outcome, e.g. { "process thread: SCHED_FIFO 60", false,
// "Operation not permitted (needs CAP_SYS_NICE or an RLIMIT_RTPRIO of 60)" }.
struct RealtimeStep {
	std::string what;
	bool ok = false;
	std::string detail;
};

// Steps from several threads; fixed slots, filled once each.
class RealtimeReport
{
public:
	static constexpr size_t kMaxSteps = 16;
	void add(const char *what, bool ok, const char *detail);
	std::vector<RealtimeStep> steps() const; // after the threads are joined
	size_t failed() const;

private:
	struct Slot {
		char what[64] = {};
		char detail[128] = {};
		bool ok = false;
	};
	std::array<Slot, kMaxSteps> slots_{};
	std::atomic<size_t> n_{ 0 };
};

// Process-wide: mlockall (when settings.lockMemory).
void applyProcessRealtime(const RealtimeSettings &settings, RealtimeReport &report);
// The calling thread: affinity, SCHED_FIFO priority, stack pre-faulting.
void applyThreadRealtime(const char *thread, const ThreadRealtime &t, size_t prefaultStackBytes,
			 RealtimeReport &report);

} // namespace pirouette::firmware
