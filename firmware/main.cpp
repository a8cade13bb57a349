// SPDX-License-Identifier: Apache-2.0
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <opencv2/core/utils/logger.hpp>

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

bool wantsHelp(int argc, char **argv, int first)
{
	for (int i = first; i < argc; ++i)
		if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
			return true;
	return false;
}
const Command &commandAt(int i) { return gCommands[i]; }

} // namespace pirouette::cli

static std::string subcommandList(const pirouette::cli::Command &c)
{
	std::string s;
	for (const pirouette::cli::Subcommand *sub = c.subcommands; sub->name; ++sub)
		s += std::string(s.empty() ? "" : ", ") + sub->name;
	return s;
}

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
	// OpenCV's own logging would print its "[ERROR]" lines before ours; every
	// failure is reported once, by the command, in its words.
	cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
	if (argc < 2) {
		fprintf(stderr, "pirouette: missing command (`pirouette help` lists them)\n");
		return 2;
	}
	if (!strcmp(argv[1], "version") || !strcmp(argv[1], "--version")) {
		if (argc > 2 && (!strcmp(argv[2], "--help") || !strcmp(argv[2], "-h"))) {
			printf("usage: pirouette version   print the version\n");
			return 0;
		}
		if (argc > 2) {
			fprintf(stderr, "pirouette version: unexpected argument '%s'\n", argv[2]);
			return 2;
		}
		printf("pirouette %s\n", PIROUETTE_VERSION);
		return 0;
	}
	if (!strcmp(argv[1], "help") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		// `help --commands`: every command and subcommand, one a line, from
		// the dispatcher's tables (what the CLI convention test walks).
		if (argc == 3 && !strcmp(argv[1], "help") && !strcmp(argv[2], "--commands")) {
			printf("version\nhelp\n");
			for (int i = 0; i < pirouette::cli::commandCount(); ++i) {
				const auto &c = pirouette::cli::commandAt(i);
				printf("%s\n", c.name);
				for (const pirouette::cli::Subcommand *sub = c.subcommands; sub && sub->name; ++sub)
					printf("%s %s\n", c.name, sub->name);
			}
			return 0;
		}
		if (argc > 2 && strcmp(argv[2], "--help") && strcmp(argv[2], "-h")) {
			fprintf(stderr,
				"pirouette help: unexpected argument '%s' (`pirouette help` lists the commands)\n",
				argv[2]);
			return 2;
		}
		usage(stdout);
		return 0;
	}
	const pirouette::cli::Command *cmd = pirouette::cli::findCommand(argv[1]);
	if (!cmd) {
		fprintf(stderr, "pirouette: unknown command '%s' (`pirouette help` lists them)\n", argv[1]);
		return 2;
	}
	if (cmd->subcommands && !(argc >= 3 && (!strcmp(argv[2], "--help") || !strcmp(argv[2], "-h")))) {
		bool known = false;
		for (const pirouette::cli::Subcommand *sub = cmd->subcommands; argc >= 3 && sub->name; ++sub)
			known = known || !strcmp(argv[2], sub->name);
		if (!known) {
			if (argc < 3)
				fprintf(stderr,
					"pirouette %s: missing subcommand (one of %s; see `pirouette %s --help`)\n",
					cmd->name, subcommandList(*cmd).c_str(), cmd->name);
			else
				fprintf(stderr, "pirouette %s: unknown subcommand '%s' (one of %s)\n", cmd->name,
					argv[2], subcommandList(*cmd).c_str());
			return 2;
		}
	}
	return cmd->run(argc - 1, argv + 1);
}
