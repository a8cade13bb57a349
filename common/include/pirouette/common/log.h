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

// Formats into a preallocated ring of fixed-size records (no allocation, no
// iostreams): safe on the hot path. Records beyond the per-second budget of a
// category are counted as suppressed, not written. The ring is drained to
// stderr by drain(), called from the non-realtime side (or at exit).
void write(Category c, Level l, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
void drain();
uint64_t suppressedCount();

// Rate limit in records per second and category; 0 = unlimited (default for tools).
void setRateLimit(uint32_t perSecond);
// The clock the rate limiter uses (ns); defaults to CLOCK_MONOTONIC. The simulator
// installs its virtual clock so replays are deterministic.
void setTimeSource(uint64_t (*nowNs)());

} // namespace pirouette::log

#define PLOG(cat, lvl, ...)                                                                                            \
	do {                                                                                                           \
		if (::pirouette::log::enabled(::pirouette::log::Category::cat, ::pirouette::log::Level::lvl))          \
			::pirouette::log::write(::pirouette::log::Category::cat, ::pirouette::log::Level::lvl,         \
						__VA_ARGS__);                                                          \
	} while (0)
