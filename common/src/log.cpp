// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/log.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <mutex>
#include <thread>

#include "pirouette/common/monotonic.h"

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

uint64_t monotonicNs() { return uint64_t(common::monotonicNs()); }

struct State {
	std::array<std::atomic<uint8_t>, size_t(Category::Count)> levels{};
	std::array<Record, kRingRecords> ring{};
	size_t head = 0;  // next write
	size_t tail = 0;  // next drain
	std::mutex mutex; // writers are rare and short; never held across I/O on the hot path
	std::atomic<uint64_t> suppressed{ 0 };
	uint32_t perSecond = 0;
	uint64_t (*now)() = monotonicNs;
	int fd = STDERR_FILENO;
	bool drainerRunning = false;
	std::atomic<uint64_t> callerFlushes{ 0 }, drained{ 0 };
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

void emit(int fd, const Record &r)
{
	char line[kRecordBytes + 32];
	int n = snprintf(line, sizeof(line), "[%s] %s: %s\n", kCategoryNames[size_t(r.cat)],
			 kLevelNames[size_t(r.level)], r.text);
	if (n > 0) {
		ssize_t w = ::write(fd, line, size_t(n) < sizeof(line) ? size_t(n) : sizeof(line) - 1);
		(void)w;
	}
}

void flushLocked(State &s)
{
	while (s.tail != s.head) {
		emit(s.fd, s.ring[s.tail % kRingRecords]);
		s.tail++;
	}
}

// The drainer: copies a batch out under the lock, writes it without.
struct Drainer {
	std::mutex m;
	std::condition_variable cv;
	bool stop = false;
	std::thread thread;
};

Drainer &drainer()
{
	static Drainer d;
	return d;
}

// Writes out what is in the ring now; returns the records written.
size_t drainBatches(State &s)
{
	constexpr size_t kBatch = 32;
	static Record batch[kBatch]; // the drainer thread's only (drain() holds the lock)
	size_t total = 0;
	for (;;) {
		size_t n = 0;
		int fd;
		{
			std::lock_guard<std::mutex> lock(s.mutex);
			while (s.tail != s.head && n < kBatch)
				batch[n++] = s.ring[s.tail++ % kRingRecords];
			fd = s.fd;
		}
		if (n == 0)
			return total;
		for (size_t i = 0; i < n; ++i)
			emit(fd, batch[i]);
		total += n;
		s.drained.fetch_add(n, std::memory_order_relaxed);
	}
}

bool overBudget(State &s, std::atomic<uint64_t> &windowStart, std::atomic<uint32_t> &count)
{
	if (!s.perSecond)
		return false;
	const uint64_t t = s.now();
	if (t - windowStart.load(std::memory_order_relaxed) >= 1000000000ull) {
		windowStart.store(t, std::memory_order_relaxed);
		count.store(0, std::memory_order_relaxed);
	}
	return count.fetch_add(1, std::memory_order_relaxed) + 1 > s.perSecond;
}

std::array<std::atomic<uint64_t>, size_t(Category::Count)> gCatWindow{};
std::array<std::atomic<uint32_t>, size_t(Category::Count)> gCatCount{};

void vwrite(Site *site, Category c, Level l, const char *fmt, va_list ap)
{
	State &s = state();
	std::lock_guard<std::mutex> lock(s.mutex);
	const bool over = site ? overBudget(s, site->windowStart, site->count)
			       : overBudget(s, gCatWindow[size_t(c)], gCatCount[size_t(c)]);
	if (over) {
		s.suppressed.fetch_add(1, std::memory_order_relaxed);
		return;
	}
	if (s.head - s.tail == kRingRecords) {
		s.tail++; // overwrite the oldest; counted so nothing is lost silently
		s.suppressed.fetch_add(1, std::memory_order_relaxed);
	}
	Record &r = s.ring[s.head % kRingRecords];
	r.cat = c;
	r.level = l;
	vsnprintf(r.text, sizeof(r.text), fmt, ap);
	s.head++;
	if (s.perSecond == 0 && !s.drainerRunning) {
		flushLocked(s); // tools: print at once
		s.callerFlushes.fetch_add(1, std::memory_order_relaxed);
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
	va_list ap;
	va_start(ap, fmt);
	vwrite(nullptr, c, l, fmt, ap);
	va_end(ap);
}

void writeAt(Site &site, Category c, Level l, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vwrite(&site, c, l, fmt, ap);
	va_end(ap);
}

void drain()
{
	State &s = state();
	std::lock_guard<std::mutex> lock(s.mutex);
	flushLocked(s);
}

bool startDrainer()
{
	State &s = state();
	Drainer &d = drainer();
	{
		std::lock_guard<std::mutex> lock(s.mutex);
		if (s.drainerRunning)
			return true;
		s.drainerRunning = true;
	}
	d.stop = false;
	try {
		d.thread = std::thread([&d, &s] {
			// Low priority: the loop's threads come first.
			(void)setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
			std::unique_lock<std::mutex> l(d.m);
			while (!d.stop) {
				d.cv.wait_for(l, std::chrono::milliseconds(20), [&d] { return d.stop; });
				l.unlock();
				drainBatches(s);
				l.lock();
			}
		});
	} catch (...) {
		std::lock_guard<std::mutex> lock(s.mutex);
		s.drainerRunning = false;
		return false;
	}
	return true;
}

void stopDrainer()
{
	State &s = state();
	Drainer &d = drainer();
	if (!d.thread.joinable())
		return;
	{
		std::lock_guard<std::mutex> l(d.m);
		d.stop = true;
	}
	d.cv.notify_all();
	d.thread.join();
	drainBatches(s);
	std::lock_guard<std::mutex> lock(s.mutex);
	s.drainerRunning = false;
}

uint64_t callerFlushes() { return state().callerFlushes.load(); }
uint64_t drainedRecords() { return state().drained.load(); }

void setOutput(int fd)
{
	std::lock_guard<std::mutex> lock(state().mutex);
	state().fd = fd >= 0 ? fd : STDERR_FILENO;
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
