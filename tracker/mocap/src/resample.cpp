// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <cmath>

#include "pirouette/mocap/mocap.h"

namespace pirouette::mocap {

using body::Pose;

std::vector<Pose<double>> resample(const std::vector<Pose<double>> &poses, double fpsIn, double fpsOut)
{
	if (!(fpsIn > 0) || !(fpsOut > 0))
		throw std::invalid_argument("resample: fps must be positive");
	std::vector<Pose<double>> out;
	if (poses.empty())
		return out;
	const double duration = double(poses.size() - 1) / fpsIn;
	// Frame k at time k / fpsOut; a tiny epsilon keeps the exact last frame
	// (e.g. 120 -> 30 fps on 4k+1 frames).
	const size_t n = size_t(std::floor(duration * fpsOut + 1e-9)) + 1;
	out.resize(n);
	for (size_t k = 0; k < n; ++k) {
		const double x = double(k) * fpsIn / fpsOut; // input frame index
		size_t i = size_t(std::floor(x + 1e-9));
		if (i >= poses.size() - 1) {
			out[k] = poses.back();
			continue;
		}
		double t = x - double(i);
		if (t < 1e-9) {
			out[k] = poses[i];
			continue;
		}
		const Pose<double> &a = poses[i], &b = poses[i + 1];
		Pose<double> &p = out[k];
		// Interpolating θ linearly would cut through the wrong poses where θ
		// changes branch or wraps at a limit (docs/body-model.md).
		for (int s = 0; s < body::kNumSegments; ++s) {
			const auto seg = body::Segment(s);
			const int d0 = body::kSegments[s].firstDof;
			if (body::kSegments[s].dofCount == 3) {
				const Eigen::Quaterniond qa(jointRotation(seg, a.theta)),
					qb(jointRotation(seg, b.theta));
				jointAngles(seg, qa.slerp(t, qb).toRotationMatrix(), a.theta, p.theta);
			} else if (body::kSegments[s].dofCount == 1) {
				const double ta = a.theta[size_t(d0)];
				p.theta[size_t(d0)] =
					hingeIntoLimits(d0, ta + t * body::wrapAngle(b.theta[size_t(d0)] - ta), ta);
			}
		}
		p.rootPos = a.rootPos + t * (b.rootPos - a.rootPos);
		p.root = body::slerpShortest(a.root, b.root, t);
	}
	return out;
}

std::vector<std::array<double, body::kNumFeatures>> sequenceFeatures(const std::vector<Pose<double>> &poses, double fps)
{
	std::vector<std::array<double, body::kNumFeatures>> y(poses.size());
	for (size_t i = 0; i < poses.size(); ++i)
		body::computeFeatures<double>(poses[i > 0 ? i - 1 : 0], poses[i], fps, y[i]);
	return y;
}

ThetaStats thetaStats(const std::vector<Pose<double>> &poses)
{
	ThetaStats s;
	if (poses.empty())
		return s;
	s.min = s.max = poses[0].theta;
	for (size_t i = 1; i < poses.size(); ++i)
		for (size_t d = 0; d < size_t(body::kNumDof); ++d) {
			const double t = poses[i].theta[d];
			s.min[d] = std::min(s.min[d], t);
			s.max[d] = std::max(s.max[d], t);
			s.maxStep[d] = std::max(s.maxStep[d], std::fabs(t - poses[i - 1].theta[d]));
			s.maxWrappedStep[d] =
				std::max(s.maxWrappedStep[d], std::fabs(body::wrapAngle(t - poses[i - 1].theta[d])));
		}
	return s;
}

} // namespace pirouette::mocap
