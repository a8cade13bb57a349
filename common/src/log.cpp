// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/log.h"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <mutex>

namespace pirouette::log {
namespace {

constexpr size_t kRecordBytes = 240;
constexpr size_t kRingRecords = 256;
constexpr const char *kCategoryNames[] = {
	"Camera", "Trigger", "Can", "Udp", "Tracker", "Loop", "Train", "Image", "Sim"
};
constexpr const char *kLevelNames[] = { "debug", "info", "warn", "error", "off" };
static_assert(sizeof(kCategoryNames) / sizeof(kCategoryNames[0]) == size_t(Category::Count));

struct Record {
	Category cat;
	Level level;
	char text[kRecordBytes];
};

uint64_t monotonicNs()
{
	timespec ts{};
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}

struct State {
	std::array<std::atomic<uint8_t>, size_t(Category::Count)> levels{};
	std::array<Record, kRingRecords> ring{};
	size_t head = 0;  // next write
	size_t tail = 0;  // next drain
	std::mutex mutex; // writers are rare and short; never held across I/O on the hot path
	std::atomic<uint64_t> suppressed{ 0 };
	uint32_t perSecond = 0;
	std::array<uint64_t, size_t(Category::Count)> windowStart{};
	std::array<uint32_t, size_t(Category::Count)> windowCount{};
	uint64_t (*now)() = monotonicNs;
	State()
	{
		for (auto &l : levels)
			l.store(uint8_t(Level::Info));
	}
};

State &state()
{
	static State s;
	return s;
}

void flushLocked(State &s)
{
	while (s.tail != s.head) {
		const Record &r = s.ring[s.tail % kRingRecords];
		char line[kRecordBytes + 32];
		int n = snprintf(line, sizeof(line), "[%s] %s: %s\n", kCategoryNames[size_t(r.cat)],
				 kLevelNames[size_t(r.level)], r.text);
		if (n > 0) {
			ssize_t w =
				::write(STDERR_FILENO, line, size_t(n) < sizeof(line) ? size_t(n) : sizeof(line) - 1);
			(void)w;
		}
		s.tail++;
	}
}

} // namespace

void setLevel(Category c, Level l) { state().levels[size_t(c)].store(uint8_t(l)); }

void setAllLevels(Level l)
{
	for (auto &x : state().levels)
		x.store(uint8_t(l));
}

bool enabled(Category c, Level l)
{
	return uint8_t(l) >= state().levels[size_t(c)].load(std::memory_order_relaxed) && l != Level::Off;
}

static bool parseLevel(const char *s, size_t n, Level &out)
{
	for (size_t i = 0; i < sizeof(kLevelNames) / sizeof(kLevelNames[0]); ++i) {
		if (strlen(kLevelNames[i]) == n && strncmp(kLevelNames[i], s, n) == 0) {
			out = Level(i);
			return true;
		}
	}
	return false;
}

bool parseLevels(const char *spec)
{
	const char *p = spec;
	while (*p) {
		const char *end = strchr(p, ',');
		size_t len = end ? size_t(end - p) : strlen(p);
		const char *eq = static_cast<const char *>(memchr(p, '=', len));
		Level l;
		if (!eq) {
			if (!parseLevel(p, len, l))
				return false;
			setAllLevels(l);
		} else {
			size_t catLen = size_t(eq - p);
			bool found = false;
			for (size_t i = 0; i < size_t(Category::Count); ++i) {
				if (strlen(kCategoryNames[i]) == catLen &&
				    strncasecmp(kCategoryNames[i], p, catLen) == 0) {
					if (!parseLevel(eq + 1, len - catLen - 1, l))
						return false;
					setLevel(Category(i), l);
					found = true;
				}
			}
			if (!found)
				return false;
		}
		p += len;
		if (*p == ',')
			++p;
	}
	return true;
}

void write(Category c, Level l, const char *fmt, ...)
{
	State &s = state();
	std::lock_guard<std::mutex> lock(s.mutex);
	if (s.perSecond) {
		uint64_t t = s.now();
		size_t ci = size_t(c);
		if (t - s.windowStart[ci] >= 1000000000ull) {
			s.windowStart[ci] = t;
			s.windowCount[ci] = 0;
		}
		if (++s.windowCount[ci] > s.perSecond) {
			s.suppressed.fetch_add(1, std::memory_order_relaxed);
			return;
		}
	}
	if (s.head - s.tail == kRingRecords) {
		s.tail++; // overwrite the oldest; counted so nothing is lost silently
		s.suppressed.fetch_add(1, std::memory_order_relaxed);
	}
	Record &r = s.ring[s.head % kRingRecords];
	r.cat = c;
	r.level = l;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(r.text, sizeof(r.text), fmt, ap);
	va_end(ap);
	s.head++;
	if (s.perSecond == 0)
		flushLocked(s); // tools: print at once
}

void drain()
{
	State &s = state();
	std::lock_guard<std::mutex> lock(s.mutex);
	flushLocked(s);
}

uint64_t suppressedCount() { return state().suppressed.load(); }

void setRateLimit(uint32_t perSecond)
{
	std::lock_guard<std::mutex> lock(state().mutex);
	state().perSecond = perSecond;
}

void setTimeSource(uint64_t (*nowNs)())
{
	std::lock_guard<std::mutex> lock(state().mutex);
	state().now = nowNs ? nowNs : monotonicNs;
}

} // namespace pirouette::log
