// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/appearance.h"

#include <cmath>

#include <Eigen/LU>

namespace pirouette::evidence {

namespace {

Eigen::Matrix3f covFromShape(const BlobShape &s)
{
	Eigen::Matrix3f c;
	c << s.cov[0], s.cov[1], s.cov[2], s.cov[1], s.cov[3], s.cov[4], s.cov[2], s.cov[4], s.cov[5];
	return c;
}

bool isSpd(const Eigen::Matrix3f &c)
{
	// Sylvester's criterion on the leading minors.
	const float m1 = c(0, 0);
	const float m2 = c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0);
	const float m3 = c.determinant();
	return m1 > 0.f && m2 > 0.f && m3 > 0.f && std::isfinite(m3);
}

} // namespace

void BlobMixture::refresh(int i)
{
	const Eigen::Matrix3f &c = cov[i];
	const float det = c.determinant();
	covInv[i] = c.inverse();
	logDet[i] = std::log(det > 1e-30f ? det : 1e-30f);
}

Status validateShapes(std::span<const BlobShape> shapes, int boneCount)
{
	if (shapes.empty())
		return Status::error(-EINVAL, "appearance: no blob shapes");
	if (shapes.size() > size_t(kMaxBlobs))
		return Status::error(-E2BIG, "appearance: more blobs than kMaxBlobs");
	if (boneCount <= 0 || boneCount > kMaxBones)
		return Status::error(-E2BIG, "appearance: bone count outside (0, kMaxBones]");
	for (const BlobShape &s : shapes) {
		if (s.bone < 0 || s.bone >= boneCount)
			return Status::error(-EINVAL, "appearance: blob bone index out of range");
		if (!isSpd(covFromShape(s)))
			return Status::error(-EINVAL, "appearance: blob covariance not positive definite");
		if (!(s.weight > 0.f) || !(s.colourVar > 0.f))
			return Status::error(-EINVAL, "appearance: blob weight or colour variance not > 0");
		if (s.reserved != 0)
			return Status::error(-EINVAL, "appearance: blob reserved field not 0");
	}
	return Status::ok();
}

void generate(std::span<const BlobShape> shapes, std::span<const BoneFrame> bones, BlobMixture &out)
{
	const int n = int(shapes.size());
	out.count = n;
	for (int i = 0; i < n; i++) {
		const BlobShape &s = shapes[i];
		const BoneFrame &b = bones[s.bone];
		const Eigen::Vector3f mu(s.mean[0], s.mean[1], s.mean[2]);
		out.mean[i] = b.rotation * mu + b.origin;
		const Eigen::Matrix3f cl = covFromShape(s);
		out.cov[i] = b.rotation * cl * b.rotation.transpose();
		// A rotation leaves the determinant alone; the inverse rotates too.
		out.covInv[i] = b.rotation * cl.inverse() * b.rotation.transpose();
		out.logDet[i] = std::log(cl.determinant());
		out.colour[i] = Eigen::Vector3f(s.colour[0], s.colour[1], s.colour[2]);
		out.colourVar[i] = s.colourVar;
		out.weight[i] = s.weight;
		out.bone[i] = int16_t(s.bone);
		out.origin[i] = b.origin;
	}
}

Status AppearanceModel::init(std::span<const BlobShape> shapes, int boneCount)
{
	Status st = validateShapes(shapes, boneCount);
	if (!st)
		return st;
	count_ = int(shapes.size());
	boneCount_ = boneCount;
	float sum = 0.f;
	for (int i = 0; i < count_; i++) {
		shapes_[i] = shapes[i];
		sum += shapes[i].weight;
	}
	// Weights are a mixture: normalise once so eq. (6) sees Σα = 1.
	for (int i = 0; i < count_; i++)
		shapes_[i].weight /= sum;
	return Status::ok();
}

Status AppearanceModel::setGeometry(std::span<const BlobShape> shapes)
{
	if (int(shapes.size()) != count_)
		return Status::error(-EINVAL, "appearance: setGeometry needs the model's blob count");
	Status st = validateShapes(shapes, boneCount_);
	if (!st)
		return st;
	float sum = 0.f;
	for (int i = 0; i < count_; i++)
		sum += shapes[size_t(i)].weight;
	for (int i = 0; i < count_; i++) {
		BlobShape &d = shapes_[size_t(i)];
		const BlobShape &s = shapes[size_t(i)];
		d.bone = s.bone;
		for (int k = 0; k < 3; k++)
			d.mean[k] = s.mean[k];
		for (int k = 0; k < 6; k++)
			d.cov[k] = s.cov[k];
		d.weight = s.weight / sum;
	}
	return Status::ok();
}

void AppearanceModel::generate(std::span<const BoneFrame> bones, BlobMixture &out) const
{
	evidence::generate(shapes(), bones, out);
}

void AppearanceModel::updateColours(const BlobMixture &fitted, float rate)
{
	const int n = fitted.count < count_ ? fitted.count : count_;
	for (int i = 0; i < n; i++) {
		if (!(fitted.weight[i] > 0.f))
			continue;
		for (int k = 0; k < 3; k++)
			shapes_[i].colour[k] += rate * (fitted.colour[i][k] - shapes_[i].colour[k]);
		shapes_[i].colourVar += rate * (fitted.colourVar[i] - shapes_[i].colourVar);
	}
}

} // namespace pirouette::evidence
