// SPDX-License-Identifier: Apache-2.0
// `pirouette firmware --config CFG [--rig RIG] [--recording DIR] [--model M] [--frames N]`:
// the box firmware entry point. Loads the firmware config (config.h) and the
// rig, lets the board's composition root (roots/board_*.cpp) build the
// backends, runs the frame loop until the end of the stream, N frames or
// SIGINT/SIGTERM, and prints what it did (docs/firmware.md).
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "pirouette/common/log.h"
#include "pirouette/common/path_message.h"

#include "cli/command.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace pirouette::cli {

namespace {

std::atomic<bool> gStop{ false };

void onSignal(int) { gStop.store(true); }

std::atomic<bool> gRelearn{ false };

void onRelearn(int) { gRelearn.store(true); } // SIGUSR1: learn the background again

void usage(FILE *out)
{
	fprintf(out,
		"usage: pirouette firmware --config CFG.yaml [options]\n"
		"  --rig RIG.yaml     the rig (cameras, calibration); overrides `rig:` of the config\n"
		"  --recording DIR    sim board: replay this recording (pirouette sim render) instead of\n"
		"                     rendering the config's sim.clip live\n"
		"  --model M          model image (overrides tracker.model / slots of the config)\n"
		"  --frames N         stop after N frame sets, or N trigger periods once the trigger\n"
		"                     is lost (default: end of stream or Ctrl-C)\n"
		"  --board sim|replay|linux  override the config's board (replay: --recording DIR on\n"
		"                     any build, the cross builds included)\n"
		"  --realtime         sim and replay boards: publish at the rig's frame rate in real time (paced),\n"
		"                     not as fast as the tracker computes\n");
}

int runFirmwareCommand(int argc, char **argv)
{
	std::string cfgPath, rigPath, board;
	firmware::RunOptions opts;
	if (wantsHelp(argc, argv, 1)) {
		usage(stdout);
		return 0;
	}
	for (int i = 1; i < argc; ++i) {
		const std::string a = argv[i];
		auto next = [&](const char *what) -> const char * {
			if (i + 1 >= argc) {
				fprintf(stderr, "pirouette firmware: %s needs a value\n", what);
				exit(2);
			}
			return argv[++i];
		};
		if (a == "--help" || a == "-h") {
			usage(stdout);
			return 0;
		} else if (a == "--config")
			cfgPath = next("--config");
		else if (a == "--rig")
			rigPath = next("--rig");
		else if (a == "--recording")
			opts.recordingDir = next("--recording");
		else if (a == "--model")
			opts.modelPath = next("--model");
		else if (a == "--realtime")
			opts.paced = true;
		else if (a == "--board")
			board = next("--board");
		else if (a == "--frames") {
			char *end = nullptr;
			const char *v = next("--frames");
			opts.frames = strtoull(v, &end, 10);
			if (!end || *end) {
				fprintf(stderr, "pirouette firmware: --frames: expected a number, got '%s'\n", v);
				return 2;
			}
		} else {
			fprintf(stderr, "pirouette firmware: unknown %s %s (see `pirouette firmware --help`)\n",
				a.size() > 1 && a[0] == '-' ? "option" : "argument", a.c_str());
			return 2;
		}
	}
	if (cfgPath.empty()) {
		fprintf(stderr,
			"pirouette firmware: --config CFG.yaml is required (see `pirouette firmware --help`)\n");
		return 2;
	}
	// First: a re-learn request during start-up must not end the process
	// (SIGUSR1's default action); it is taken at the run's first tick.
	std::signal(SIGUSR1, onRelearn);
	std::string err;
	firmware::FirmwareConfig cfg;
	if (::access(cfgPath.c_str(), R_OK) != 0) {
		fprintf(stderr, "pirouette firmware: --config %s: %s\n", common::pathForMessage(cfgPath).c_str(),
			strerror(errno));
		return 1;
	}
	if (!firmware::loadFirmwareConfig(cfgPath, cfg, &err)) {
		fprintf(stderr, "pirouette firmware: %s\n", err.c_str());
		return 1;
	}
	const bool replayBoard = board == "replay";
	if (board == "sim")
		cfg.board = firmware::Board::Sim;
	else if (board == "linux")
		cfg.board = firmware::Board::Linux;
	else if (!board.empty() && !replayBoard) {
		fprintf(stderr, "pirouette firmware: --board: expected sim, replay or linux, got '%s'\n",
			board.c_str());
		return 2;
	}
	if (replayBoard && opts.recordingDir.empty()) {
		fprintf(stderr, "pirouette firmware: --board replay needs --recording DIR\n");
		return 2;
	}
	if (rigPath.empty())
		rigPath = cfg.rig;
	if (rigPath.empty()) {
		fprintf(stderr, "pirouette firmware: no rig: pass --rig RIG.yaml or set `rig:` in %s\n",
			cfgPath.c_str());
		return 2;
	}
	common::Rig rig;
	if (!common::loadRig(rigPath, rig, &err)) {
		fprintf(stderr, "pirouette firmware: %s\n", err.c_str());
		return 1;
	}
	std::unique_ptr<firmware::BoardRoot> root = replayBoard                           ? firmware::makeReplayBoard()
						    : cfg.board == firmware::Board::Linux ? firmware::makeLinuxBoard()
											  : firmware::makeSimBoard();
	if (!root && replayBoard) {
		fprintf(stderr, "pirouette firmware: the replay board is not in this build (no libspng)\n");
		return 1;
	}
	if (!root) {
		fprintf(stderr, "pirouette firmware: the sim board is not in this build (host builds only: it needs "
				"the mocap readers); use --board replay --recording DIR or --board linux\n");
		return 1;
	}
	firmware::BoardIo io;
	if (!root->build(cfg, rig, opts, io, &err)) {
		fprintf(stderr, "pirouette firmware: %s board: %s\n", root->name(), err.c_str());
		return 1;
	}
	std::signal(SIGINT, onSignal);
	std::signal(SIGTERM, onSignal);
	opts.stop = &gStop;
	opts.relearn = &gRelearn;
	firmware::RunReport rep;
	rep.board = root->name();
	// Logging off the loop's threads: records go to the ring, a low-priority
	// thread writes them out, at most 5 per second from each message site.
	log::setRateLimit(5);
	if (!log::startDrainer())
		fprintf(stderr, "pirouette firmware: warning: no log drainer thread; logs are written at exit\n");
	const bool ran = firmware::runFirmware(cfg, rig, opts, io, rep, &err);
	log::stopDrainer();
	log::drain();
	if (!ran) {
		fprintf(stderr, "pirouette firmware: %s\n", err.c_str());
		return 1;
	}
	if (log::suppressedCount())
		fprintf(stderr, "pirouette firmware: %llu log records suppressed (rate limit or full ring)\n",
			(unsigned long long)log::suppressedCount());
	fputs(firmware::formatReport(rep).c_str(), stdout);
	return 0;
}

} // namespace

static const Registrar kReg{ { "firmware", "the box firmware: config + rig -> cameras, trigger, tracker, CAN/OSC",
			       runFirmwareCommand } };

} // namespace pirouette::cli
