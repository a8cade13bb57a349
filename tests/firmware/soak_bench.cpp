// SPDX-License-Identifier: Apache-2.0
// The soak (toolchain/soak.sh; ctest label `bench`, a short run by default):
// the whole firmware run -- runFirmware() on the live sim board (synthetic
// walker, 4 cameras at 96x72 by default), the real tracking pipeline, candump and OSC sinks, the
// supervisor -- for N frame sets with three faults injected:
//   - a trigger outage: 150 missed pulses (5 s of rig time) from 30 % of the run,
//   - a camera unplug: camera 1 dead (dequeue -ENODEV) for 90 slots from 50 %,
//   - an overrun burst: 30 frame sets from 70 % each stalled 80 ms in real
//     time (> two frame periods) inside the cameras' dequeue.
// It checks, and prints, that every event is in the run report, that the
// loop thread allocates nothing after warm-up outside the simulator's own
// calls (the simulated cameras render and the clip's FK runs inside
// dequeue: host code, not the box's), how many allocations all other threads
// made, and the resident set size every 1000 frame sets (flat = growth after
// warm-up below --rss-slack-kib). Leaks: run it under ASan (LeakSanitizer
// at exit), as toolchain/soak.sh does.
//
// Allocation counting: under ASan, the sanitizer's malloc hooks (every
// malloc and operator new of every thread, per-thread attribution); in other
// builds the common_testing tripwire (operator new and malloc, all threads,
// armed on the loop thread outside the simulator's calls).
//
//   firmware_soak_bench [--frames N] [--warmup N] [--paced] [--rig RIG] [--model M] [--out DIR] [--rss-slack-kib K]
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "pirouette/common/log.h"
#include "pirouette/common/rig.h"
#include "pirouette/common/testing/alloc_tripwire.h"
#include "pirouette/model/model.h"

#include "config.h"
#include "roots/board.h"

#if defined(__SANITIZE_ADDRESS__)
#define SOAK_ASAN 1
// The sanitizer runtime's public interface (GCC ships no header for it).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void *, size_t),
							 void (*free_hook)(const volatile void *));
extern "C" void __sanitizer_print_stack_trace();
#endif

using namespace pirouette;

namespace {

// ---- allocation accounting ----

std::atomic<bool> gArmed{ false };
thread_local bool tLoopThread = false;
thread_local int tInSim = 0; // > 0 inside a simulator (HAL) call
std::atomic<uint64_t> gLoopAllocs{ 0 }, gOtherAllocs{ 0 };
std::atomic<uint64_t> gFirstLoopAllocBytes{ 0 };

#if SOAK_ASAN
void onMalloc(const volatile void *, size_t size)
{
	if (!gArmed.load(std::memory_order_relaxed))
		return;
	if (tLoopThread) {
		if (tInSim > 0)
			return;
		const uint64_t n = gLoopAllocs.fetch_add(1);
		if (n == 0)
			gFirstLoopAllocBytes.store(size);
		if (n < 3) {
			fprintf(stderr, "soak: allocation of %zu bytes on the loop thread after warm-up:\n", size);
			__sanitizer_print_stack_trace();
		}
	} else {
		gOtherAllocs.fetch_add(1);
	}
}
void onFree(const volatile void *) {}
#endif

void arm()
{
	gArmed.store(true);
#if !SOAK_ASAN
	common::tripwire::arm();
#endif
}

// Inside a simulator call: its allocations are the host simulator's.
struct SimCall {
	SimCall()
	{
		if (tInSim++ == 0 && gArmed.load()) {
#if !SOAK_ASAN
			common::tripwire::disarm();
#endif
		}
	}
	~SimCall()
	{
		if (--tInSim == 0 && gArmed.load()) {
#if !SOAK_ASAN
			common::tripwire::arm();
#endif
		}
	}
};

uint64_t loopAllocations()
{
#if SOAK_ASAN
	return gLoopAllocs.load();
#else
	return common::tripwire::allocations();
#endif
}

// Resident set size (KiB) from /proc/self/statm, without allocating.
long rssKib()
{
	char buf[128];
	const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return -1;
	const ssize_t n = ::read(fd, buf, sizeof(buf) - 1);
	::close(fd);
	if (n <= 0)
		return -1;
	buf[n] = 0;
	long size = 0, resident = 0;
	if (sscanf(buf, "%ld %ld", &size, &resident) != 2)
		return -1;
	return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// ---- fault injection and accounting around the sim board's backends ----

struct Soak {
	uint64_t warmup = 300;
	uint64_t stopAt = 0; // the last frame set: counting ends with its release
	uint64_t edges = 0;
	long rssAtEnd = 0; // at the release of the last frame set
	// --max-seconds: the timer sets stopRequest; the loop thread ends the
	// counting at the next release and only then sets stop (RunOptions::stop).
	std::atomic<bool> stopRequest{ false };
	std::atomic<bool> *stop = nullptr;
	uint64_t burstFrom = 0, burstTo = 0; // edges in [from, to): cameras stall
	int64_t stallNs = 80'000'000;
	uint64_t stalls = 0;
	std::vector<long> rss;       // every 1000 edges after warm-up
	std::vector<uint64_t> rssAt; // edge count of each sample
	long rssAtWarmup = 0;
};

class SoakTrigger final : public hal::Trigger
{
public:
	SoakTrigger(hal::Trigger &inner, Soak &soak) : inner_(inner), soak_(soak) {}
	Status configure(const hal::TriggerConfig &c) override
	{
		SimCall in;
		return inner_.configure(c);
	}
	Status start() override
	{
		SimCall in;
		return inner_.start();
	}
	Status stop() override
	{
		SimCall in;
		return inner_.stop();
	}
	uint64_t skippedSlots() const override { return inner_.skippedSlots(); }
	Status waitEdge(hal::TriggerEdge &out, int64_t timeoutNs) override
	{
		Status s;
		{
			SimCall in;
			s = inner_.waitEdge(out, timeoutNs);
			if (s) {
				soak_.edges++;
				if (soak_.edges == soak_.warmup) {
					soak_.rssAtWarmup = rssKib();
					arm();
				} else if (soak_.edges > soak_.warmup && soak_.edges % 1000 == 0 &&
					   soak_.rss.size() < soak_.rss.capacity()) {
					soak_.rss.push_back(rssKib()); // reserved: no allocation
					soak_.rssAt.push_back(soak_.edges);
				}
			}
		}
		return s;
	}

private:
	hal::Trigger &inner_;
	Soak &soak_;
};

class SoakCamera final : public hal::Camera
{
public:
	SoakCamera(hal::Camera &inner, Soak &soak, bool stalls) : inner_(inner), soak_(soak), stalls_(stalls) {}
	const char *name() const override { return inner_.name(); }
	hal::CameraState state() const override { return inner_.state(); }
	Status configure(const hal::CameraConfig &c) override
	{
		SimCall in;
		return inner_.configure(c);
	}
	Status start() override
	{
		SimCall in;
		return inner_.start();
	}
	Status stop() override
	{
		SimCall in;
		return inner_.stop();
	}
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override
	{
		SimCall in;
		if (stalls_ && soak_.edges >= soak_.burstFrom && soak_.edges < soak_.burstTo &&
		    lastStalled_ != soak_.edges) {
			// The overrun burst: this frame set takes stallNs of real time.
			lastStalled_ = soak_.edges;
			soak_.stalls++;
			timespec ts{ time_t(soak_.stallNs / 1'000'000'000), long(soak_.stallNs % 1'000'000'000) };
			while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
			}
		}
		return inner_.dequeue(out, timeoutNs);
	}
	Status release(const hal::FrameBuffer &f) override
	{
		SimCall in;
		const Status s = inner_.release(f);
		if ((soak_.edges >= soak_.stopAt || soak_.stopRequest.load()) && gArmed.load()) {
			// The last frame set is done: what follows is the end-of-run report.
			gArmed.store(false);
#if !SOAK_ASAN
			common::tripwire::disarm();
#endif
			soak_.rssAtEnd = rssKib();
		}
		if (soak_.stopRequest.load() && soak_.stop)
			soak_.stop->store(true);
		return s;
	}

private:
	hal::Camera &inner_;
	Soak &soak_;
	bool stalls_;
	uint64_t lastStalled_ = ~uint64_t(0);
};

// An OSC receiver on loopback that reads and counts what arrives.
struct Receiver {
	int fd = -1;
	int port = 0;
	std::atomic<bool> stop{ false };
	std::atomic<uint64_t> datagrams{ 0 };
	std::thread th;
	bool open()
	{
		fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
		sockaddr_in a{};
		a.sin_family = AF_INET;
		a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
		socklen_t len = sizeof(a);
		if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr *>(&a), sizeof(a)) != 0 ||
		    ::getsockname(fd, reinterpret_cast<sockaddr *>(&a), &len) != 0)
			return false;
		port = ntohs(a.sin_port);
		timeval tv{ 0, 100'000 };
		::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
		th = std::thread([this] {
			char buf[65536];
			while (!stop.load())
				if (::recv(fd, buf, sizeof(buf), 0) > 0)
					datagrams++;
		});
		return true;
	}
	void close()
	{
		stop.store(true);
		if (th.joinable())
			th.join();
		if (fd >= 0)
			::close(fd);
	}
};

int check(bool ok, const char *what, int &failures)
{
	printf("  [%s] %s\n", ok ? "ok" : "FAIL", what);
	failures += ok ? 0 : 1;
	return ok;
}

} // namespace

int main(int argc, char **argv)
{
	uint64_t frames = 600, warmup = 150; // the ctest smoke run; toolchain/soak.sh passes --frames
	bool paced = false;
	long rssSlackKib = 4096;
	long maxSeconds = 0; // > 0: stop (cleanly, with the report) after this long
	std::string out = "/tmp/pirouette-soak";
	// 4 cameras at 96x72 (the replay test's rig): the whole pipeline at a
	// size an ASan build can run for 10^5 frame sets; --rig for another.
	std::string rigPath = std::string(PIROUETTE_TEST_DATA_DIR) + "/replay/jj4/rig.yaml";
	std::string modelPath;
	for (int i = 1; i < argc; ++i) {
		const std::string a = argv[i];
		auto val = [&]() -> const char * {
			return i + 1 < argc ? argv[++i] : "";
		};
		if (a == "--frames")
			frames = strtoull(val(), nullptr, 10);
		else if (a == "--warmup")
			warmup = strtoull(val(), nullptr, 10);
		else if (a == "--paced")
			paced = true;
		else if (a == "--out")
			out = val();
		else if (a == "--max-seconds")
			maxSeconds = strtol(val(), nullptr, 10);
		else if (a == "--model")
			modelPath = val();
		else if (a == "--rig")
			rigPath = val();
		else if (a == "--rss-slack-kib")
			rssSlackKib = strtol(val(), nullptr, 10);
		else {
			fprintf(stderr,
				"usage: %s [--frames N] [--warmup N] [--paced] [--rig RIG] [--model M] [--max-seconds S] [--out DIR] [--rss-slack-kib K]\n",
				argv[0]);
			return 2;
		}
	}
	if (frames < 500 || warmup < 100 || warmup * 4 > frames) {
		fprintf(stderr, "soak: --frames >= 500 and 100 <= --warmup <= frames / 4\n");
		return 2;
	}
	tLoopThread = true;
#if SOAK_ASAN
	__sanitizer_install_malloc_and_free_hooks(onMalloc, onFree);
#endif
	(void)!system(("mkdir -p '" + out + "'").c_str());

	// The faults, in trigger slots (slot k = the k-th pulse; missed pulses
	// give no edge, so slots run ahead of processed sets by the outage).
	const uint64_t outageFrom = frames * 3 / 10, outageSlots = 150;
	const uint64_t unplugFrom = frames / 2 + outageSlots, unplugSlots = 90;
	Soak soak;
	soak.warmup = warmup;
	soak.stopAt = frames;
	soak.burstFrom = frames * 7 / 10;
	soak.burstTo = soak.burstFrom + 30;
	soak.rss.reserve(frames / 1000 + 2);
	soak.rssAt.reserve(frames / 1000 + 2);
	const std::string faults = out + "/soak_faults.yaml";
	{
		std::ofstream f(faults);
		f << "%YAML:1.0\n---\nseed: 11\nbackground_frames: 30\ntrigger:\n   missed_pulses: [ ";
		for (uint64_t k = 0; k < outageSlots; ++k)
			f << (k ? ", " : "") << outageFrom + k;
		f << " ]\ncameras:\n   - { index: 1, die_at: " << unplugFrom
		  << ", revive_at: " << unplugFrom + unplugSlots << " }\n";
	}

	std::string err;
	firmware::FirmwareConfig cfg;
	if (!firmware::loadFirmwareConfig(std::string(PIROUETTE_SOURCE_DIR) + "/config/firmware/sim.yaml", cfg, &err)) {
		fprintf(stderr, "soak: %s\n", err.c_str());
		return 1;
	}
	common::Rig rig;
	if (!common::loadRig(rigPath, rig, &err)) {
		fprintf(stderr, "soak: %s\n", err.c_str());
		return 1;
	}
	// The untrained example model by default (the cheapest tracker: an ASan
	// build runs it fastest); --model for another (e.g. the demo's
	// tests/data/replay/jj13.pmdl, about 10x the tracker time per frame).
	if (modelPath.empty()) {
		modelPath = out + "/soak_model.pmdl";
		image::Diagnostic why;
		if (!model::writeModelImage(model::exampleModel(), modelPath, {}, &why)) {
			fprintf(stderr, "soak: %s\n", why.message());
			return 1;
		}
	}
	Receiver rx;
	if (!rx.open()) {
		fprintf(stderr, "soak: no UDP receiver\n");
		return 1;
	}
	cfg.sim.clip = "synthetic";
	cfg.sim.frames = int(frames + 1000);
	cfg.sim.faults = faults;
	cfg.can.logPath = out + "/soak.candump";
	cfg.osc.port = rx.port;
	cfg.tracker.particles = 50;

	firmware::RunOptions opts;
	opts.frames = frames;
	opts.modelPath = modelPath;
	opts.paced = paced;
	std::unique_ptr<firmware::BoardRoot> root = firmware::makeSimBoard();
	firmware::BoardIo io;
	if (!root || !root->build(cfg, rig, opts, io, &err)) {
		fprintf(stderr, "soak: sim board: %s\n", err.c_str());
		return 1;
	}
	SoakTrigger trig(*io.trigger, soak);
	std::vector<std::unique_ptr<SoakCamera>> cams;
	for (int c = 0; c < io.cameraCount; ++c) {
		cams.push_back(std::make_unique<SoakCamera>(*io.cameras[size_t(c)], soak, c == 0));
		io.cameras[size_t(c)] = cams.back().get();
	}
	io.trigger = &trig;
	io.streamFrames = 0;

	log::setRateLimit(5);
	(void)log::startDrainer();
	// --max-seconds: a timer asks the run to stop like SIGTERM would.
	std::atomic<bool> stop{ false }, timerDone{ false };
	opts.stop = &stop;
	soak.stop = &stop;
	std::thread timer;
	if (maxSeconds > 0)
		timer = std::thread([&] {
			for (long i = 0; i < maxSeconds * 10 && !timerDone.load(); ++i)
				std::this_thread::sleep_for(std::chrono::milliseconds(100));
			if (!timerDone.load())
				soak.stopRequest.store(true);
		});
	firmware::RunReport rep;
	rep.board = root->name();
	const time_t t0 = time(nullptr);
	const bool ran = firmware::runFirmware(cfg, rig, opts, io, rep, &err);
	gArmed.store(false);
	timerDone.store(true);
	if (timer.joinable())
		timer.join();
	const bool stoppedEarly = stop.load();
#if !SOAK_ASAN
	common::tripwire::disarm();
#endif
	log::stopDrainer();
	log::drain();
	rx.close();
	if (!ran) {
		fprintf(stderr, "soak: %s\n", err.c_str());
		return 1;
	}
	const long rssEnd = rssKib();
	printf("%s", firmware::formatReport(rep).c_str());

	int failures = 0;
	const uint64_t loopAllocs = loopAllocations();
	printf("soak: %llu frame sets (%llu warm-up), %ld s, %s, %s build\n", (unsigned long long)rep.frames,
	       (unsigned long long)warmup, long(time(nullptr) - t0),
	       paced ? "paced (--realtime)" : "as fast as possible",
#if SOAK_ASAN
	       "ASan"
#else
	       "non-ASan"
#endif
	);
	printf("soak: allocations after warm-up: loop thread %llu%s, other threads %llu\n",
	       (unsigned long long)loopAllocs,
	       loopAllocs ? (" (first " + std::to_string(gFirstLoopAllocBytes.load()) + " bytes)").c_str() : "",
#if SOAK_ASAN
	       (unsigned long long)gOtherAllocs.load()
#else
	       0ull
#endif
	);
	long rssMin = soak.rssAtWarmup, rssMax = soak.rssAtWarmup;
	printf("soak: RSS KiB at warm-up %ld", soak.rssAtWarmup);
	for (size_t i = 0; i < soak.rss.size(); ++i) {
		rssMin = std::min(rssMin, soak.rss[i]);
		rssMax = std::max(rssMax, soak.rss[i]);
		if (i % 10 == 9 || i + 1 == soak.rss.size())
			printf(", at %llu: %ld", (unsigned long long)soak.rssAt[i], soak.rss[i]);
	}
	rssMax = std::max(rssMax, soak.rssAtEnd);
	printf(", at the last set %ld (min %ld, max %ld); after the report %ld\n", soak.rssAtEnd, rssMin, rssMax,
	       rssEnd);
	printf("soak: faults: outage slots %llu..%llu, camera 1 dead slots %llu..%llu, %llu stalls of %.0f ms from set "
	       "%llu; OSC datagrams received %llu\n",
	       (unsigned long long)outageFrom, (unsigned long long)(outageFrom + outageSlots - 1),
	       (unsigned long long)unplugFrom, (unsigned long long)(unplugFrom + unplugSlots - 1),
	       (unsigned long long)soak.stalls, double(soak.stallNs) * 1e-6, (unsigned long long)soak.burstFrom,
	       (unsigned long long)rx.datagrams.load());

	printf("soak: checks\n");
	if (stoppedEarly)
		printf("soak: STOPPED by --max-seconds %ld after %llu of %llu frame sets\n", maxSeconds,
		       (unsigned long long)rep.frames, (unsigned long long)frames);
	check(rep.frames == frames, "every frame set processed (frames == --frames)", failures);
	check(rep.poses == rep.frames, "a pose per frame set to every sink", failures);
	bool sinksClean = true;
	for (const firmware::SinkSummary &s : rep.sinks)
		sinksClean = sinksClean && s.published == rep.frames && s.errors == 0 && s.dropped == 0;
	check(sinksClean, "sinks: every pose published, 0 errors, 0 dropped", failures);
	check(rep.triggerOutages == 1 && rep.longestOutageS >= 4.9 && rep.longestOutageS < 5.5,
	      "trigger outage in the report: 1 outage, longest ~5 s", failures);
	check(rep.droppedFrames == unplugSlots && rep.partialSets == unplugSlots,
	      "camera unplug in the report: 90 dropped camera frames, 90 partial sets", failures);
	const firmware::StageSummary *acq = nullptr;
	for (const firmware::StageSummary &s : rep.stages)
		if (std::string(s.name) == "acquire")
			acq = &s;
	check(soak.stalls == 30 && acq && acq->maxMs >= 80.0, "overrun burst: 30 stalls, acquire max >= 80 ms",
	      failures);
	if (paced)
		check(rep.paced && rep.pacer.reanchors >= 1 && rep.pacer.late >= 1,
		      "overrun burst in the pacer's line: late poses and a schedule restart", failures);
	check(rep.processErrors == 0, "0 process errors", failures);
	check(loopAllocs == 0, "0 allocations on the loop thread after warm-up (outside the simulator)", failures);
	check(soak.rssAtWarmup > 0 && soak.rssAtEnd > 0 && rssMax - soak.rssAtWarmup <= rssSlackKib,
	      ("flat RSS: growth after warm-up <= " + std::to_string(rssSlackKib) + " KiB").c_str(), failures);
	check(rx.datagrams.load() >= rep.frames, "OSC receiver got a bundle per pose", failures);
	printf("soak: %s (%d failed checks; leaks: LeakSanitizer at exit in ASan builds)\n",
	       failures ? "FAILED" : "passed", failures);
	return failures ? 1 : 0;
}
