// SPDX-License-Identifier: Apache-2.0
// `pirouette mocap info|convert|features|table`: motion-capture clips through
// the 19-DOF body model (tracker_mocap, docs/mocap.md). Host tool.

#include "pirouette/mocap/mocap.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/command.h"

namespace {

using namespace pirouette;
namespace fs = std::filesystem;

const char *kUsage =
	"usage: pirouette mocap <sub> ...\n"
	"  info CLIP [--json]                  frames, fps, duration, joints, retargeting residual\n"
	"  info CLIP --angles [--fps F]        ... and per DOF the θ range and the largest |Δθ| per frame\n"
	"                                      (at F, default the clip's rate): Euler flips show up here\n"
	"  convert CLIP OUT.bvh [--fps F]      retarget onto the 19-DOF model and write BVH (mm)\n"
	"  features CLIP [--fps F] -o OUT.csv  paper §3 features y = [θ, θ̇, exp(q̇)] (rates per second)\n"
	"  table DIR [--json] [--angles]       info for every clip under DIR (AMC paired with DIR/**/<subject>.asf);\n"
	"                                      --angles adds the θ range per DOF over all clips vs the joint limits\n"
	"CLIP is a BVH file, or an ASF and an AMC file (either order): `info 13.asf 13_29.amc`.\n"
	"Options: --unit-mm U (mm per BVH unit; default: guessed from the skeleton).\n";

bool hasExt(const std::string &p, const char *ext)
{
	std::string e = fs::path(p).extension().string();
	std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
	return e == ext;
}

struct Args {
	std::vector<std::string> pos;
	bool json = false;
	bool angles = false;
	double fps = 0;
	double unitMm = 0;
	std::string out;
};

bool parseArgs(int argc, char **argv, int first, Args &a)
{
	for (int i = first; i < argc; ++i) {
		const std::string s = argv[i];
		auto value = [&](const char *name) -> const char * {
			if (i + 1 >= argc) {
				std::fprintf(stderr, "pirouette mocap: %s needs a value\n", name);
				return nullptr;
			}
			return argv[++i];
		};
		if (s == "--json") {
			a.json = true;
		} else if (s == "--angles") {
			a.angles = true;
		} else if (s == "--fps" || s == "--unit-mm") {
			const char *v = value(s.c_str());
			if (!v)
				return false;
			char *end = nullptr;
			const double x = std::strtod(v, &end);
			if (!end || *end || !(x > 0) || !std::isfinite(x)) {
				std::fprintf(stderr, "pirouette mocap: %s expects a positive number, got '%s'\n",
					     s.c_str(), v);
				return false;
			}
			(s == "--fps" ? a.fps : a.unitMm) = x;
		} else if (s == "-o" || s == "--output") {
			const char *v = value(s.c_str());
			if (!v)
				return false;
			a.out = v;
		} else if (s.size() > 1 && s[0] == '-') {
			std::fprintf(stderr, "pirouette mocap: unknown option '%s'\n", s.c_str());
			return false;
		} else {
			a.pos.push_back(s);
		}
	}
	return true;
}

// Takes the CLIP (1 or 2 paths) from the front of pos.
mocap::Clip loadFromArgs(std::vector<std::string> &pos, const Args &a)
{
	mocap::LoadOptions opt;
	opt.bvhUnitMm = a.unitMm;
	if (pos.size() >= 2 && (hasExt(pos[0], ".asf") || hasExt(pos[1], ".asf")) &&
	    (hasExt(pos[0], ".amc") || hasExt(pos[1], ".amc"))) {
		const std::string asf = hasExt(pos[0], ".asf") ? pos[0] : pos[1];
		const std::string amc = hasExt(pos[0], ".amc") ? pos[0] : pos[1];
		pos.erase(pos.begin(), pos.begin() + 2);
		return mocap::loadAsfAmc(asf, amc, opt);
	}
	if (pos.empty())
		throw pirouette::cli::UsageError("missing CLIP (a .bvh file, or a .asf and a .amc file)");
	if (hasExt(pos[0], ".amc") || hasExt(pos[0], ".asf"))
		throw std::runtime_error(pos[0] +
					 ": an AMC clip needs its ASF skeleton and vice versa (give both files)");
	const std::string p = pos[0];
	pos.erase(pos.begin());
	return mocap::loadBvh(p, opt);
}

std::string jsonEscape(const std::string &s)
{
	std::string o;
	for (char c : s) {
		if (c == '"' || c == '\\') {
			o += '\\';
			o += c;
		} else if (static_cast<unsigned char>(c) < 0x20) {
			char b[8];
			std::snprintf(b, sizeof(b), "\\u%04x", c);
			o += b;
		} else {
			o += c;
		}
	}
	return o;
}

struct AngleStats {
	std::array<double, body::kNumDof> lo, hi;
	std::array<long, body::kNumDof> outside{};
	long frames = 0;
	AngleStats()
	{
		lo.fill(1e300);
		hi.fill(-1e300);
	}
	void add(const std::vector<body::Pose<double>> &poses)
	{
		for (const auto &p : poses) {
			++frames;
			for (int d = 0; d < body::kNumDof; ++d) {
				const double t = p.theta[size_t(d)];
				lo[size_t(d)] = std::min(lo[size_t(d)], t);
				hi[size_t(d)] = std::max(hi[size_t(d)], t);
				if (t < body::kDofs[size_t(d)].minRad || t > body::kDofs[size_t(d)].maxRad)
					++outside[size_t(d)];
			}
		}
	}
	void print() const
	{
		std::printf("\n| DOF | θ min deg | θ max deg | limits deg | frames outside |\n|---|---|---|---|---|\n");
		for (int d = 0; d < body::kNumDof; ++d) {
			const auto &k = body::kDofs[size_t(d)];
			std::printf("| %s | %.1f | %.1f | %.0f … %.0f | %.2f %% |\n", k.name,
				    lo[size_t(d)] * 180 / M_PI, hi[size_t(d)] * 180 / M_PI, k.minRad / body::kDeg,
				    k.maxRad / body::kDeg,
				    frames ? 100.0 * double(outside[size_t(d)]) / double(frames) : 0.0);
		}
		std::printf("(%ld retargeted frames)\n", frames);
	}
};

struct Info {
	std::string clip;
	int frames = 0;
	double fps = 0;
	int joints = 0;
	std::string format;
	double unitMm = 0;
	bool retargeted = false;
	double mean = 0, max = 0;
	std::string error;
};

Info infoOf(const mocap::Clip &c, AngleStats *angles = nullptr)
{
	Info i;
	i.clip = c.path;
	i.frames = c.frames;
	i.fps = c.fps;
	i.joints = c.jointCount();
	i.format = c.format;
	i.unitMm = c.unitMm;
	try {
		const mocap::Retargeted r = mocap::retarget(c);
		i.retargeted = true;
		i.mean = r.residualMeanMm;
		i.max = r.residualMaxMm;
		if (angles)
			angles->add(r.poses);
	} catch (const std::exception &e) {
		i.error = e.what();
	}
	return i;
}

std::string toJson(const Info &i)
{
	char buf[512];
	std::string s = "{\"clip\": \"" + jsonEscape(i.clip) + "\", \"format\": \"" + i.format + "\"";
	std::snprintf(buf, sizeof(buf),
		      ", \"frames\": %d, \"fps\": %.6g, \"duration_s\": %.6g, \"joints\": %d, \"unit_mm\": %.6g",
		      i.frames, i.fps, i.fps > 0 ? i.frames / i.fps : 0.0, i.joints, i.unitMm);
	s += buf;
	if (i.retargeted) {
		std::snprintf(buf, sizeof(buf), ", \"residual_mm_mean\": %.3f, \"residual_mm_max\": %.3f", i.mean,
			      i.max);
		s += buf;
	} else {
		s += ", \"residual_mm_mean\": null, \"residual_mm_max\": null, \"retarget_error\": \"" +
		     jsonEscape(i.error) + "\"";
	}
	return s + "}";
}

void printText(const Info &i)
{
	std::printf("clip        %s (%s)\n", i.clip.c_str(), i.format.c_str());
	std::printf("frames      %d\nfps         %.6g\nduration_s  %.3f\njoints      %d\nunit_mm     %.6g\n", i.frames,
		    i.fps, i.fps > 0 ? i.frames / i.fps : 0.0, i.joints, i.unitMm);
	if (i.retargeted)
		std::printf("residual_mm mean %.2f max %.2f (15 evaluation joints, 19-DOF model)\n", i.mean, i.max);
	else
		std::printf("residual_mm n/a: %s\n", i.error.c_str());
}

int printAngles(const mocap::Clip &c, const Args &a)
{
	if (a.json)
		throw std::runtime_error("info --angles prints a text table (no --json)");
	const mocap::Retargeted r = mocap::retarget(c);
	const double fps = a.fps > 0 ? a.fps : r.fps;
	const mocap::ThetaStats st = mocap::thetaStats(mocap::resample(r.poses, r.fps, fps));
	printText(infoOf(c));
	std::printf(
		"\n| DOF | θ min deg | θ max deg | span deg | max |Δθ| deg/frame at %.6g fps | ... wrapped | limits deg "
		"|\n|---|---|---|---|---|---|---|\n",
		fps);
	for (size_t d = 0; d < size_t(body::kNumDof); ++d) {
		const auto &k = body::kDofs[d];
		std::printf("| %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.0f … %.0f |\n", k.name, st.min[d] * 180 / M_PI,
			    st.max[d] * 180 / M_PI, (st.max[d] - st.min[d]) * 180 / M_PI, st.maxStep[d] * 180 / M_PI,
			    st.maxWrappedStep[d] * 180 / M_PI, k.minRad / body::kDeg, k.maxRad / body::kDeg);
	}
	return 0;
}

int cmdInfo(Args &a)
{
	mocap::Clip c = loadFromArgs(a.pos, a);
	if (!a.pos.empty())
		throw std::runtime_error("unexpected argument '" + a.pos[0] + "'");
	if (a.angles)
		return printAngles(c, a);
	const Info i = infoOf(c);
	if (a.json)
		std::printf("%s\n", toJson(i).c_str());
	else
		printText(i);
	return 0;
}

int cmdConvert(Args &a)
{
	mocap::Clip c = loadFromArgs(a.pos, a);
	if (a.pos.size() != 1)
		throw std::runtime_error("convert needs exactly one output path after CLIP");
	const mocap::Retargeted r = mocap::retarget(c);
	const double fps = a.fps > 0 ? a.fps : r.fps;
	const auto poses = a.fps > 0 ? mocap::resample(r.poses, r.fps, fps) : r.poses;
	mocap::writeBvh(a.pos[0], r.model, poses, fps);
	std::fprintf(stderr, "wrote %s: %zu frames at %.6g fps (residual mean %.2f mm, max %.2f mm)\n",
		     a.pos[0].c_str(), poses.size(), fps, r.residualMeanMm, r.residualMaxMm);
	return 0;
}

int cmdFeatures(Args &a)
{
	mocap::Clip c = loadFromArgs(a.pos, a);
	if (!a.pos.empty())
		throw std::runtime_error("unexpected argument '" + a.pos[0] + "'");
	if (a.out.empty())
		throw std::runtime_error("features needs -o OUT.csv");
	const mocap::Retargeted r = mocap::retarget(c);
	const double fps = a.fps > 0 ? a.fps : r.fps;
	const auto poses = mocap::resample(r.poses, r.fps, fps);
	const auto y = mocap::sequenceFeatures(poses, fps);
	std::string s = "frame,time_s";
	for (int k = 0; k < body::kNumFeatures; ++k) {
		s += ',';
		s += body::featureName(k);
	}
	s += '\n';
	char buf[64];
	for (size_t i = 0; i < y.size(); ++i) {
		std::snprintf(buf, sizeof(buf), "%zu,%.6f", i, double(i) / fps);
		s += buf;
		for (double v : y[i]) {
			std::snprintf(buf, sizeof(buf), ",%.9g", v);
			s += buf;
		}
		s += '\n';
	}
	mocap::writeFileAtomically(a.out, s);
	std::fprintf(stderr, "wrote %s: %zu frames x %d features at %.6g fps\n", a.out.c_str(), y.size(),
		     body::kNumFeatures, fps);
	return 0;
}

int cmdTable(Args &a)
{
	if (a.pos.size() != 1)
		throw std::runtime_error("table needs one directory");
	std::vector<std::string> files;
	for (const auto &e : fs::recursive_directory_iterator(a.pos[0]))
		if (e.is_regular_file() && (hasExt(e.path().string(), ".bvh") || hasExt(e.path().string(), ".amc")))
			files.push_back(e.path().string());
	std::sort(files.begin(), files.end());
	std::vector<std::string> asfs;
	for (const auto &e : fs::recursive_directory_iterator(a.pos[0]))
		if (e.is_regular_file() && hasExt(e.path().string(), ".asf"))
			asfs.push_back(e.path().string());
	mocap::LoadOptions opt;
	opt.bvhUnitMm = a.unitMm;
	int failures = 0;
	AngleStats angles;
	if (!a.json)
		std::printf(
			"| clip | format | frames | fps | duration_s | joints | residual mean mm | residual max mm |\n"
			"|---|---|---|---|---|---|---|---|\n");
	for (const std::string &f : files) {
		const std::string rel = fs::relative(f, a.pos[0]).string();
		Info i;
		try {
			mocap::Clip c;
			if (hasExt(f, ".amc")) {
				// <subject>_<trial>.amc uses <subject>.asf (CMU layout).
				const std::string stem = fs::path(f).stem().string();
				const std::string subject = stem.substr(0, stem.find('_'));
				std::string asf;
				for (const auto &s : asfs)
					if (fs::path(s).stem().string() == subject)
						asf = s;
				if (asf.empty())
					throw std::runtime_error(f + ": no " + subject + ".asf under " + a.pos[0]);
				c = mocap::loadAsfAmc(asf, f, opt);
			} else {
				c = mocap::loadBvh(f, opt);
			}
			i = infoOf(c, a.angles ? &angles : nullptr);
		} catch (const std::exception &e) {
			i.error = e.what();
			++failures;
		}
		i.clip = rel;
		if (a.json) {
			std::printf("%s\n", toJson(i).c_str());
		} else if (i.retargeted) {
			std::printf("| %s | %s | %d | %.6g | %.3f | %d | %.2f | %.2f |\n", rel.c_str(),
				    i.format.c_str(), i.frames, i.fps, i.frames / i.fps, i.joints, i.mean, i.max);
		} else {
			std::printf("| %s | %s | %d | %.6g | %.3f | %d | n/a | %s |\n", rel.c_str(), i.format.c_str(),
				    i.frames, i.fps, i.fps > 0 ? i.frames / i.fps : 0.0, i.joints, i.error.c_str());
		}
	}
	if (a.angles && !a.json)
		angles.print();
	return failures ? 1 : 0;
}

int run(int argc, char **argv)
{
	if (argc < 2 || pirouette::cli::wantsHelp(argc, argv, 1)) {
		std::fputs(kUsage, argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	Args a;
	if (!parseArgs(argc, argv, 2, a))
		return 2; // parseArgs printed the line
	const std::string sub = argv[1];
	try {
		if (sub == "info")
			return cmdInfo(a);
		if (sub == "convert")
			return cmdConvert(a);
		if (sub == "features")
			return cmdFeatures(a);
		if (sub == "table")
			return cmdTable(a);
	} catch (const pirouette::cli::UsageError &e) {
		std::fprintf(stderr, "pirouette mocap %s: %s\n", sub.c_str(), e.what());
		return 2;
	} catch (const std::exception &e) {
		std::fprintf(stderr, "pirouette mocap %s: %s\n", sub.c_str(), e.what());
		return 1;
	}
	std::fprintf(stderr, "pirouette mocap: unknown subcommand '%s'\n", sub.c_str());
	return 2;
}

const pirouette::cli::Subcommand kSubs[] = { { "info" }, { "convert" }, { "features" }, { "table" }, { nullptr } };
const pirouette::cli::Registrar kReg{ { "mocap", "motion capture: info, convert to 19-DOF BVH, features", run,
					kSubs } };

} // namespace
