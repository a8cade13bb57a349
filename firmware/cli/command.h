// SPDX-License-Identifier: Apache-2.0
#pragma once

namespace pirouette::cli {

// A `pirouette <name> ...` subcommand. Each cli/<name>.cpp registers one with
// a file-scope `static const Registrar kReg{...}`; main() dispatches on argv[1].
// run() gets argv starting at the subcommand's own arguments (argv[0] = name)
// and returns the process exit code (0 ok, 1 failure, 2 usage error).
struct Command {
	const char *name;
	const char *summary; // one line for `pirouette help`
	int (*run)(int argc, char **argv);
};

struct Registrar {
	explicit Registrar(const Command &command);
};

const Command *findCommand(const char *name);
int commandCount();
const Command &commandAt(int i);

} // namespace pirouette::cli
