// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <atomic>
#include <cstdarg>
#include <cstdint>

namespace pirouette::log {

enum class Category : uint8_t { Camera, Trigger, Can, Udp, Tracker, Loop, Train, Image, Sim, Count };
enum class Level : uint8_t { Debug, Info, Warn, Error, Off };

// Levels are set at run time per category (e.g. from `--log Camera=debug`).
void setLevel(Category c, Level l);
void setAllLevels(Level l);
bool enabled(Category c, Level l);
// Parses "Camera=debug,Tracker=warn" or a single level name; false on bad input.
bool parseLevels(const char *spec);

// Rate-limit state of one PLOG call site (a function-local static, constant-
// initialised: no guard, no allocation).
struct Site {
	std::atomic<uint64_t> windowStart{ 0 };
	std::atomic<uint32_t> count{ 0 };
};

// Formats into a preallocated ring of fixed-size records (no allocation, no
// iostreams, one short mutex, no I/O): safe on the hot path. Records beyond
// the per-second budget of their call site (PLOG) or category (write()
// without a site) are counted as suppressed, not written; so is the oldest
// record when the ring is full. Where the records go:
//  - a drainer thread (startDrainer(), the firmware) writes them out every
//    20 ms at low priority, outside the lock: the caller never does I/O;
//  - without one and with no rate limit (tools) write() prints at once;
//  - otherwise drain(), from the non-realtime side (or at exit).
void write(Category c, Level l, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
void writeAt(Site &site, Category c, Level l, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
void drain();
uint64_t suppressedCount();

// The drainer thread (nice 10, SCHED_OTHER). stopDrainer() drains the rest
// and joins. false when it could not be started (then write() keeps to the
// rules above).
bool startDrainer();
void stopDrainer();
// Records written out by write() itself on the caller's thread (0 while a
// drainer runs), and by the drainer.
uint64_t callerFlushes();
uint64_t drainedRecords();
// Where records go (default stderr); for tests.
void setOutput(int fd);

// Rate limit in records per second and call site (PLOG) or category;
// 0 = unlimited (default for tools).
void setRateLimit(uint32_t perSecond);
// The clock the rate limiter uses (ns); defaults to CLOCK_MONOTONIC. The simulator
// installs its virtual clock so replays are deterministic.
void setTimeSource(uint64_t (*nowNs)());

} // namespace pirouette::log

#define PLOG(cat, lvl, ...)                                                                                            \
	do {                                                                                                           \
		if (::pirouette::log::enabled(::pirouette::log::Category::cat, ::pirouette::log::Level::lvl)) {        \
			static ::pirouette::log::Site plogSite_;                                                       \
			::pirouette::log::writeAt(plogSite_, ::pirouette::log::Category::cat,                          \
						  ::pirouette::log::Level::lvl, __VA_ARGS__);                          \
		}                                                                                                      \
	} while (0)
