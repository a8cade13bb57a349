// SPDX-License-Identifier: Apache-2.0
#include "pirouette/common/config_reader.h"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

using namespace pirouette;

namespace {

std::string writeText(const std::string &name, const std::string &text)
{
	const std::string path = testing::TempDir() + "cfgreader_" + std::to_string(getpid()) + "_" + name;
	std::ofstream(path, std::ios::binary) << text;
	return path;
}

std::string check(const std::string &text, int *line)
{
	*line = -1;
	return common::checkConfigText(text, line);
}

} // namespace

// Every YAML file the repo ships passes the text check and parses.
TEST(ConfigReader, ProjectConfigsPass)
{
	for (const char *f :
	     { "config/firmware/sim.yaml", "config/firmware/linux-example.yaml", "config/rigs/sim4.yaml",
	       "config/rigs/sim5.yaml", "config/train/dance.yaml", "config/train/jumping-jacks.yaml" }) {
		common::ConfigReader r;
		EXPECT_TRUE(r.open(std::string(PIROUETTE_SOURCE_DIR) + "/" + f, "test")) << f << ": " << r.error();
		EXPECT_TRUE(r.root().isMap()) << f;
	}
}

// The input that hung OpenCV's YAML parser (fuzz_train_config, 15000 runs; now
// a seed of the fuzz corpora) is refused by the text check at once, with the
// line, before cv::FileStorage sees it.
TEST(ConfigReader, ParserHangInputFailsFast)
{
	const std::string path =
		std::string(PIROUETTE_SOURCE_DIR) + "/tests/fuzz/corpus/fuzz_train_config/regress-parser-hang.yaml";
	const auto t0 = std::chrono::steady_clock::now();
	common::ConfigReader r;
	EXPECT_FALSE(r.open(path, "training config"));
	EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
	EXPECT_NE(r.error().find(path + ":2: not a training config YAML file"), std::string::npos) << r.error();

	// The same shape in plain ASCII (minimised): a scalar after "---" on its line.
	int line = 0;
	EXPECT_NE(check("%YAML:1.0\n---a:0\n.0\n-", &line), "");
	EXPECT_EQ(line, 2);
	EXPECT_NE(check("%YAML:1.0\n--- a: 0\n.0\n-", &line).find("stand alone"), std::string::npos);
}

TEST(ConfigReader, TextCheckRules)
{
	int line = 0;
	EXPECT_EQ(check("%YAML:1.0\n---\n# c\na: 1\nb:\n  - { x: [1, 2] }\n...\n", &line), "");
	EXPECT_EQ(check("a: 1\r\nb: \"t\"\r\n", &line), "");
	EXPECT_EQ(check("\"quoted key\": 1\n", &line), "");
	EXPECT_EQ(check("a: \xc3\xa9t\xc3\xa9\n", &line), ""); // UTF-8 in a value
	EXPECT_NE(check("a: 1\nb: \x01\n", &line).find("control character"), std::string::npos);
	EXPECT_EQ(line, 2);
	EXPECT_NE(check("a: \xf6\n", &line).find("not UTF-8"), std::string::npos);
	EXPECT_NE(check(std::string("a: 1\0b", 6), &line).find("control character"), std::string::npos);
	EXPECT_NE(check("just a scalar\n", &line).find("mapping"), std::string::npos);
	EXPECT_NE(check("- a\n- b\n", &line).find("mapping"), std::string::npos);
	EXPECT_NE(check("  a: 1\n", &line).find("column 0"), std::string::npos);
	EXPECT_NE(check("a:1\n", &line).find("mapping"), std::string::npos);
	EXPECT_NE(check("a: 1\n%TAG ! x\n", &line).find("directive"), std::string::npos);
	EXPECT_EQ(line, 2);
	EXPECT_NE(check("a: 1\n---\nb: 2\n", &line).find("one document"), std::string::npos);
	EXPECT_NE(check("", &line).find("no fields"), std::string::npos);
	EXPECT_NE(check("a: " + std::string(40, '[') + "\n", &line).find("nested"), std::string::npos);
	EXPECT_NE(check("a: " + std::string(common::kMaxConfigBytes, 'x'), &line).find("larger"), std::string::npos);
}

TEST(ConfigReader, ErrorsNameFileLineAndField)
{
	const std::string path = writeText("lines.yaml", "%YAML:1.0\n---\ntop: 1\nouter:\n  inner:\n    leaf: x\n"
							 "cams:\n  -\n    name: a\n  -\n    name: b\n"
							 "flow: { k: 1 }\n");
	common::ConfigReader r;
	ASSERT_TRUE(r.open(path, "test")) << r.error();
	EXPECT_EQ(r.lineOf("top"), 3);
	EXPECT_EQ(r.lineOf("outer.inner.leaf"), 6);
	EXPECT_EQ(r.lineOf("cams[1].name"), 11);
	EXPECT_EQ(r.lineOf("cams[0].name"), 9);
	EXPECT_EQ(r.lineOf("flow.k"), 12);
	EXPECT_EQ(r.lineOf("missing"), 0);
	int leaf = 0;
	r.integer(r.root()["outer"]["inner"], "leaf", "outer.inner.", leaf, 0, 10);
	EXPECT_EQ(r.error(), path + ":6: outer.inner.leaf: expected a number");
	r.fail("top", "second error"); // the first one stays
	EXPECT_EQ(r.error(), path + ":6: outer.inner.leaf: expected a number");

	common::ConfigReader k;
	ASSERT_TRUE(k.open(path, "test"));
	k.known(k.root(), "", { "top", "outer", "cams" });
	EXPECT_EQ(k.error(), path + ":12: flow: unknown field (expected one of top, outer, cams)");
}

TEST(ConfigReader, RefusesWhatIsNotARegularFile)
{
	common::ConfigReader r;
	EXPECT_FALSE(r.open("/nonexistent/x.yaml", "test"));
	EXPECT_NE(r.error().find("no such file"), std::string::npos);
	const std::string fifo = testing::TempDir() + "cfgreader_fifo_" + std::to_string(getpid());
	ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
	EXPECT_FALSE(r.open(fifo, "test")); // would block on open() if read
	EXPECT_NE(r.error().find("not a regular file"), std::string::npos);
	unlink(fifo.c_str());
}
