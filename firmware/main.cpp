// SPDX-License-Identifier: Apache-2.0
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "pirouette/common/log.h"

#include "cli/command.h"

namespace pirouette::cli {
namespace {
constexpr int kMaxCommands = 32;
Command gCommands[kMaxCommands];
int gCount = 0;
} // namespace

Registrar::Registrar(const Command &command)
{
	if (gCount < kMaxCommands)
		gCommands[gCount++] = command;
}

const Command *findCommand(const char *name)
{
	for (int i = 0; i < gCount; ++i)
		if (!strcmp(gCommands[i].name, name))
			return &gCommands[i];
	return nullptr;
}

int commandCount() { return gCount; }
const Command &commandAt(int i) { return gCommands[i]; }

} // namespace pirouette::cli

static void usage(FILE *out)
{
	fprintf(out, "usage: pirouette <command> [args]\n\ncommands:\n");
	fprintf(out, "  %-10s %s\n", "version", "print the version");
	fprintf(out, "  %-10s %s\n", "help", "this list");
	for (int i = 0; i < pirouette::cli::commandCount(); ++i) {
		const auto &c = pirouette::cli::commandAt(i);
		fprintf(out, "  %-10s %s\n", c.name, c.summary);
	}
	fprintf(out, "\n`pirouette <command> --help` describes a command.\n");
}

int main(int argc, char **argv)
{
	// PIROUETTE_LOG=debug or PIROUETTE_LOG=Tracker=debug,Camera=warn (see common/log.h).
	if (const char *spec = getenv("PIROUETTE_LOG"); spec && *spec && !pirouette::log::parseLevels(spec)) {
		fprintf(stderr,
			"pirouette: PIROUETTE_LOG='%s': expected a level (debug|info|warn|error|off) or "
			"Category=level pairs separated by commas\n",
			spec);
		return 2;
	}
	if (argc < 2) {
		usage(stderr);
		return 2;
	}
	if (!strcmp(argv[1], "version") || !strcmp(argv[1], "--version")) {
		printf("pirouette %s\n", PIROUETTE_VERSION);
		return 0;
	}
	if (!strcmp(argv[1], "help") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		usage(stdout);
		return 0;
	}
	const pirouette::cli::Command *cmd = pirouette::cli::findCommand(argv[1]);
	if (!cmd) {
		fprintf(stderr, "pirouette: unknown command '%s'\n\n", argv[1]);
		usage(stderr);
		return 2;
	}
	return cmd->run(argc - 1, argv + 1);
}
