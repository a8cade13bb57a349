// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <stdexcept>

namespace pirouette::cli {

// The second word of `pirouette <command> <sub> ...`.
struct Subcommand {
	const char *name; // nullptr ends a list
};

// A `pirouette <name> ...` command. Each cli/<name>.cpp registers one with
// a file-scope `static const Registrar kReg{...}`; main() dispatches on argv[1].
// run() gets argv starting at the command's own arguments (argv[0] = name)
// and returns the process exit code (0 ok, 1 runtime failure, 2 usage error).
//
// The convention every command keeps (tests/firmware/cli_convention_test.sh
// walks `pirouette help --commands`): `--help` anywhere prints the usage on
// stdout and exits 0; a usage error prints one line on stderr and exits 2; a
// runtime failure prints one line (what failed, in the program's words) and
// exits 1; progress of long runs goes to stderr.
struct Command {
	const char *name;
	const char *summary; // one line for `pirouette help`
	int (*run)(int argc, char **argv);
	// Commands with subcommands list them here (ending with {nullptr});
	// main() refuses any other second word before run() is called, so the
	// list is the dispatcher's own and `pirouette help --commands` prints it.
	const Subcommand *subcommands = nullptr;
};

// Thrown by option parsing inside commands that use exceptions: exit code 2.
struct UsageError : std::runtime_error {
	using std::runtime_error::runtime_error;
};

// True if an argument from argv[first] on is exactly --help or -h.
bool wantsHelp(int argc, char **argv, int first);

struct Registrar {
	explicit Registrar(const Command &command);
};

const Command *findCommand(const char *name);
int commandCount();
const Command &commandAt(int i);

} // namespace pirouette::cli
