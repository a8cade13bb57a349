// SPDX-License-Identifier: Apache-2.0
// Every class of bad file gets a ParseError naming file:line and what was
// expected; random mutations never crash or hang (ASan/UBSan in CI).
#include <random>

#include <gtest/gtest.h>

#include "pirouette/mocap/mocap.h"

#include "test_util.h"

using namespace pirouette::mocap;

namespace {

const char *kBvh = "HIERARCHY\n"
		   "ROOT Hips\n"
		   "{\n"
		   "\tOFFSET 0 0 0\n"
		   "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
		   "\tJOINT LeftUpLeg\n"
		   "\t{\n"
		   "\t\tOFFSET 1.5 -1.7 0.8\n"
		   "\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
		   "\t\tEnd Site\n"
		   "\t\t{\n"
		   "\t\t\tOFFSET 0 -7 0\n"
		   "\t\t}\n"
		   "\t}\n"
		   "}\n"
		   "MOTION\n"
		   "Frames: 2\n"
		   "Frame Time: .0083333\n"
		   "1 17 3 0 0 0 10 20 30\n"
		   "1 17 3 0 0 0 11 21 31\n";

// Expects a ParseError whose message contains file:line and `what`.
void expectError(const std::string &text, int line, const std::string &what)
{
	try {
		parseBvh(text, "t.bvh");
		ADD_FAILURE() << "no error, expected: " << what;
	} catch (const ParseError &e) {
		const std::string msg = e.what();
		EXPECT_EQ(e.line(), line) << msg;
		const std::string where = line > 0 ? "t.bvh:" + std::to_string(line) + ": " : std::string("t.bvh: ");
		EXPECT_EQ(msg.rfind(where, 0), 0u) << msg;
		EXPECT_NE(msg.find(what), std::string::npos) << msg;
	}
}

std::string replaced(std::string s, const std::string &from, const std::string &to)
{
	const size_t at = s.find(from);
	EXPECT_NE(at, std::string::npos) << from;
	return s.replace(at, from.size(), to);
}

} // namespace

TEST(Malformed, GoodBaseParses)
{
	const Clip c = parseBvh(kBvh, "t.bvh");
	EXPECT_EQ(c.frames, 2);
	EXPECT_EQ(c.jointCount(), 3);
	// CRLF and tabs give the same result.
	std::string crlf;
	for (char ch : std::string(kBvh)) {
		if (ch == '\n')
			crlf += '\r';
		crlf += ch;
	}
	EXPECT_EQ(parseBvh(crlf, "t.bvh").rootPos[1], c.rootPos[1]);
}

TEST(Malformed, BvhTruncated)
{
	const std::string s(kBvh);
	expectError(s.substr(0, s.find("\t}\n}")), 13, "unexpected end of file");
	expectError(s.substr(0, s.rfind("1 17 3")), 19, "file ends after 1 of the 2 frames");
	expectError("", 0, "unexpected end of file, expected HIERARCHY");
}

TEST(Malformed, BvhChannelCount)
{
	expectError(replaced(kBvh, "11 21 31\n", "11 21\n"), 20, "expected 9 values per frame");
	expectError(replaced(kBvh, "CHANNELS 3", "CHANNELS 7"), 9, "exceeds the limit of 6");
	expectError(replaced(kBvh, "CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation"), 9, "expected a channel name");
	expectError(replaced(kBvh, "Zrotation Yrotation Xrotation\n\t\tEnd", "Zrotation Zrotation Xrotation\n\t\tEnd"),
		    9, "listed twice");
	expectError(replaced(kBvh, "1 17 3 0 0 0 11 21 31\n", "1 17 3 0 0 0 11 21 31\n1 2 3 4 5 6 7 8 9\n"), 21,
		    "more motion lines than the 2 frames");
}

TEST(Malformed, BvhNonNumeric)
{
	expectError(replaced(kBvh, "0 0 0 10 20 30", "0 0 0 10 2O 30"), 19,
		    "expected a number for a channel value, got '2O'");
	expectError(replaced(kBvh, "OFFSET 1.5", "OFFSET x1.5"), 8, "expected a number for OFFSET");
	expectError(replaced(kBvh, "0 0 0 10 20 30", "0 0 0 10 nan 30"), 19, "for a channel value: 'nan'");
	expectError(replaced(kBvh, "0 0 0 10 20 30", "0 0 0 10 1e300 30"), 19, "out of range");
	expectError(replaced(kBvh, "Frames: 2", "Frames: two"), 17, "expected a non-negative integer for frame count");
	expectError(replaced(kBvh, ".0083333", "0"), 18, "Frame Time");
}

TEST(Malformed, BvhAbsurdSizes)
{
	expectError(replaced(kBvh, "Frames: 2", "Frames: 99999999999999"), 17, "exceeds the limit");
	expectError(replaced(kBvh, "Frames: 2", "Frames: 1999999"), 20, "file ends after 2 of the 1999999 frames");
	// Too many joints: a deep chain of 600.
	std::string deep = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
	for (int i = 0; i < 600; ++i)
		deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
	try {
		parseBvh(deep, "deep.bvh");
		ADD_FAILURE();
	} catch (const ParseError &e) {
		EXPECT_NE(std::string(e.what()).find("more than 512 joints"), std::string::npos) << e.what();
	}
}

TEST(Malformed, BvhStructure)
{
	expectError(replaced(kBvh, "\tJOINT LeftUpLeg", "\tJIONT LeftUpLeg"), 6, "expected JOINT, End Site or '}'");
	expectError(replaced(kBvh, "MOTION", "MOTOIN"), 16, "expected 'MOTION'");
	expectError(replaced(kBvh, "End Site", "End Sight"), 10, "expected 'Site'");
}

namespace {

void expectAmcError(const std::string &asf, const std::string &amc, const std::string &file, int line,
		    const std::string &what)
{
	try {
		parseAsfAmc(asf, "t.asf", amc, "t.amc");
		ADD_FAILURE() << "no error, expected: " << what;
	} catch (const ParseError &e) {
		const std::string msg = e.what();
		EXPECT_EQ(e.file(), file) << msg;
		EXPECT_EQ(e.line(), line) << msg;
		EXPECT_NE(msg.find(what), std::string::npos) << msg;
	}
}

} // namespace

TEST(Malformed, AsfAmc)
{
	const std::string asf = readText(dataPath("16.asf"));
	const std::string amc = readText(dataPath("16_15_120.amc"));
	ASSERT_NO_THROW(parseAsfAmc(asf, "t.asf", amc, "t.amc"));
	// Unknown bone in the motion (line 4 is frame "1", 5 its root, 6 lowerback).
	expectAmcError(asf, replaced(amc, "lowerback", "lowerbakc"), "t.amc", 6, "unknown bone 'lowerbakc'");
	// Wrong value count.
	{
		std::string bad = amc;
		const size_t at = bad.find("ltibia");
		bad.insert(bad.find_first_of("\r\n", at), " 1.0");
		const int line = 1 + int(std::count(bad.begin(), bad.begin() + long(at), '\n'));
		expectAmcError(asf, bad, "t.amc", line, "expected 1 values for bone 'ltibia'");
	}
	// Non-numeric value.
	{
		std::string bad = amc;
		const size_t at = bad.find("root ") + 5;
		bad.replace(at, 1, "#");
		expectAmcError(asf, bad, "t.amc", 5, "expected a number for a root value");
	}
	// Truncated mid-frame: the frame lacks bones.
	{
		const size_t cut = amc.find("\n120") + 1 + 200;
		const std::string bad = amc.substr(0, cut);
		const int lastLine = 1 + int(std::count(bad.begin(), bad.end(), '\n'));
		try {
			parseAsfAmc(asf, "t.asf", bad, "t.amc");
			ADD_FAILURE();
		} catch (const ParseError &e) {
			EXPECT_NE(std::string(e.what()).find("frame 120 does not list bone"), std::string::npos)
				<< e.what();
			EXPECT_LE(e.line(), lastLine);
		}
	}
	// Frame numbering gap.
	expectAmcError(asf, replaced(amc, "\n2\r\n", "\n3\r\n"), "t.amc", 34, "expected frame number 2, got 3");
	// ASF: unknown bone in :hierarchy, bad number, missing end.
	{
		const std::string bad = replaced(asf, "lhipjoint lfemur", "lhipjoint lfemurr");
		try {
			parseAsfAmc(bad, "t.asf", amc, "t.amc");
			ADD_FAILURE();
		} catch (const ParseError &e) {
			EXPECT_EQ(e.file(), "t.asf");
			EXPECT_NE(std::string(e.what()).find("unknown bone 'lfemurr' in :hierarchy"), std::string::npos)
				<< e.what();
		}
	}
	EXPECT_THROW(parseAsfAmc(replaced(asf, "length 0.45", "length zero"), "t.asf", amc, "t.amc"), ParseError);
	EXPECT_THROW(parseAsfAmc(asf.substr(0, asf.find(":hierarchy")), "t.asf", amc, "t.amc"), ParseError);
	EXPECT_THROW(parseAsfAmc(replaced(asf, "dof rx ry rz", "dof rx ry rw"), "t.asf", amc, "t.amc"), ParseError);
	EXPECT_THROW(parseAsfAmc(asf, "t.asf", "", "t.amc"), ParseError);
	EXPECT_THROW(loadBvh("/nonexistent/x.bvh"), ParseError);
}

// Deterministic mutation fuzzing: only ParseError may come out.
TEST(Malformed, RandomMutationsNeverCrash)
{
	std::mt19937 rng(12345);
	const std::string asf = readText(dataPath("16.asf"));
	std::string amc = readText(dataPath("16_15_120.amc"));
	amc = amc.substr(0, amc.find("\n4\r\n") + 1); // 3 frames
	const char alphabet[] = "0123456789.-e {}\n\r\tABCXYZxyz:#";
	auto mutate = [&](std::string s) {
		const int n = 1 + int(rng() % 4);
		for (int k = 0; k < n && !s.empty(); ++k) {
			const size_t at = rng() % s.size();
			switch (rng() % 4) {
			case 0:
				s[at] = alphabet[rng() % (sizeof(alphabet) - 1)];
				break;
			case 1:
				s.erase(at, 1 + rng() % 8);
				break;
			case 2:
				s.insert(at, 1, alphabet[rng() % (sizeof(alphabet) - 1)]);
				break;
			default:
				s = s.substr(0, at);
				break;
			}
		}
		return s;
	};
	int errors = 0;
	for (int i = 0; i < 600; ++i) {
		try {
			parseBvh(mutate(kBvh), "m.bvh");
		} catch (const ParseError &) {
			++errors;
		}
		try {
			parseAsfAmc(i % 2 ? mutate(asf) : asf, "m.asf", i % 2 ? amc : mutate(amc), "m.amc");
		} catch (const ParseError &) {
			++errors;
		}
	}
	EXPECT_GT(errors, 300);
}
