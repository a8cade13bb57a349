// SPDX-License-Identifier: Apache-2.0
// BVH writer for 19-DOF motion: one BVH joint per body segment (kSegments
// order is already depth-first), offsets in mm, every joint with Zrotation
// Xrotation Yrotation (R = Rz Rx Ry), the root with Xposition Yposition
// Zposition first. Rigid segments (head, hands, feet) get channels too (all
// zero) because some importers mishandle joints without channels.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include "pirouette/mocap/mocap.h"

#include "euler.h"

namespace pirouette::mocap {

using namespace body;

namespace {

void appendf(std::string &s, const char *fmt, double a, double b, double c)
{
	char buf[128];
	std::snprintf(buf, sizeof(buf), fmt, a, b, c);
	s += buf;
}

} // namespace

std::string bvhText(const BodyModel &model, const std::vector<Pose<double>> &poses, double fps)
{
	if (!(fps > 0))
		throw std::invalid_argument("writeBvh: fps must be positive");
	std::string s = "HIERARCHY\n";
	// Children of each segment.
	auto children = [](int seg) {
		std::vector<int> c;
		for (int i = 0; i < kNumSegments; ++i)
			if (kSegments[i].parent == seg)
				c.push_back(i);
		return c;
	};
	std::function<void(int, int)> emit = [&](int seg, int depth) {
		const std::string ind(size_t(depth), '\t');
		s += ind + (seg == Pelvis ? "ROOT " : "JOINT ") + kSegments[seg].name + "\n" + ind + "{\n";
		const Vec3<double> off = seg == Pelvis ? Vec3<double>::Zero() : model.offset[seg];
		appendf(s, (ind + "\tOFFSET %.4f %.4f %.4f\n").c_str(), off.x(), off.y(), off.z());
		s += ind + (seg == Pelvis ? "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
					  : "\tCHANNELS 3 Zrotation Xrotation Yrotation\n");
		const auto c = children(seg);
		for (int ch : c)
			emit(ch, depth + 1);
		if (c.empty()) {
			const Vec3<double> tip = seg == Head ? model.jointOffset[JHead] : model.tip[seg];
			s += ind + "\tEnd Site\n" + ind + "\t{\n";
			appendf(s, (ind + "\t\tOFFSET %.4f %.4f %.4f\n").c_str(), tip.x(), tip.y(), tip.z());
			s += ind + "\t}\n";
		}
		s += ind + "}\n";
	};
	emit(Pelvis, 0);
	char buf[96];
	std::snprintf(buf, sizeof(buf), "MOTION\nFrames: %zu\nFrame Time: %.8f\n", poses.size(), 1.0 / fps);
	s += buf;
	std::array<Vec3<double>, kNumSegments> prev{};
	for (auto &p : prev)
		p.setZero();
	for (const Pose<double> &pose : poses) {
		appendf(s, "%.4f %.4f %.4f", pose.rootPos.x(), pose.rootPos.y(), pose.rootPos.z());
		for (int seg = 0; seg < kNumSegments; ++seg) {
			Mat3<double> r = Mat3<double>::Identity();
			if (seg == Pelvis) {
				r = pose.root.normalized().toRotationMatrix();
			} else {
				for (int k = 0; k < kSegments[seg].dofCount; ++k) {
					const int d = kSegments[seg].firstDof + k;
					r = r *
					    axisRotation<double>(kDofs[d].axis, kDofs[d].sign * pose.theta[size_t(d)]);
				}
			}
			// Z X Y order: i = Z, j = X, k = Y; windows of ±π about the previous
			// frame unwrap each channel (importers interpolate channels linearly).
			const Vec3<double> &pr = prev[size_t(seg)];
			const Vec3<double> e =
				detail::eulerDecompose(r, 2, 0, 1, pr, pr.array() - M_PI, pr.array() + M_PI);
			prev[size_t(seg)] = e;
			appendf(s, " %.6f %.6f %.6f", e[0] * 180.0 / M_PI, e[1] * 180.0 / M_PI, e[2] * 180.0 / M_PI);
		}
		s += "\n";
	}
	return s;
}

void writeFileAtomically(const std::string &path, const std::string &text)
{
	const std::string tmp = path + ".tmp";
	{
		std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
		if (!out)
			throw std::runtime_error(path + ": cannot create " + tmp);
		out << text;
		out.flush();
		if (!out) {
			std::error_code ec;
			std::filesystem::remove(tmp, ec);
			throw std::runtime_error(path + ": write failed");
		}
	}
	std::error_code ec;
	std::filesystem::rename(tmp, path, ec);
	if (ec) {
		std::filesystem::remove(tmp, ec);
		throw std::runtime_error(path + ": cannot rename " + tmp + " into place: " + ec.message());
	}
}

void writeBvh(const std::string &path, const BodyModel &model, const std::vector<Pose<double>> &poses, double fps)
{
	writeFileAtomically(path, bvhText(model, poses, fps));
}

} // namespace pirouette::mocap
