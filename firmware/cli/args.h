// SPDX-License-Identifier: Apache-2.0
#pragma once

// Command-line reading shared by the subcommands that run a tracker (track,
// track2d, bench): one argument at a time, numbers checked (a typo such as
// `--particles 5OO` is refused instead of silently becoming 0), and every
// message names the command and the option.
//
//   ArgReader args("pirouette track", argc, argv);
//   while (args.next()) {
//           if (args.is("--frames")) args.intValue(maxFrames, 1, 1'000'000);
//           else if (trackerOption(args, opts)) {}
//           else if (args.positional(recording)) {}
//           else args.unknown();
//   }
//   if (args.failed()) { fprintf(stderr, "%s\n", args.error().c_str()); return 2; }

#include <cstdint>
#include <string>
#include <vector>

#include "roots/trackers.h"

namespace pirouette::cli {

class ArgReader
{
public:
	ArgReader(const char *command, int argc, char **argv);

	// Advances to the next argument; false at the end or after an error.
	bool next();
	const std::string &arg() const { return arg_; }
	bool is(const char *option) const { return arg_ == option; }

	// The value after the current option. Each returns false (and records
	// "<command>: <option>: <what was expected>") when it is missing or bad.
	bool value(std::string &out);
	bool intValue(int &out, int min, int max);
	bool u64Value(uint64_t &out);
	bool floatValue(float &out, float min, float max);
	// Comma-separated integers, each in [min, max].
	bool intList(std::vector<int> &out, int min, int max);
	bool stringList(std::vector<std::string> &out);

	// The current argument as the positional one: true if it is not an
	// option and `out` is still empty.
	bool positional(std::string &out);
	// Records "unknown option" / "unexpected argument" for the current one.
	void unknown();
	void fail(const std::string &what);

	bool failed() const { return !error_.empty(); }
	const std::string &error() const { return error_; }

private:
	const char *command_;
	int argc_;
	char **argv_;
	int i_ = 0;
	std::string arg_;
	std::string error_;
};

// Handles the options every tracker-running command shares: --tracker,
// --particles, --seed, --param NAME=V. True if the current argument was one
// of them (consumed, or an error recorded in `args`).
bool trackerOption(ArgReader &args, firmware::TrackerOptions &opts);
// The usage lines of those options.
extern const char kTrackerOptionsUsage[];

} // namespace pirouette::cli
