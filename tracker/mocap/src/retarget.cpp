// SPDX-License-Identifier: Apache-2.0
// Retargeting a source skeleton onto the 19-DOF body model (docs/mocap.md):
//  1. segment orientations from the source joints' global rotations, each
//     re-expressed in the model's canonical segment frame by a constant
//     alignment A_s (from the rest pose and the hinge axis of knee/elbow,
//     which is estimated from the motion as the principal axis of the
//     relative rotation);
//  2. θ: Euler decomposition of each 3-DOF joint along its kDofs chain and
//     the hinge angle of each 1-DOF joint, each placed inside its joint
//     limits (jointAngles, hingeIntoLimits; the previous frame only breaks
//     ties), so θ is a function of the pose and never winds;
//  3. the subject's segment offsets: one linear least-squares fit over the
//     clip (eval-joint positions are linear in the offsets once the segment
//     rotations are known), ridge-regularised towards the rest-pose values.
// Legs and arms below the shoulder are reproduced exactly when the source
// knee/elbow is a hinge; what remains is the rigid neck/head and the single
// spine joint standing in for CMU's lowerback/upperback/thorax chain.

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "pirouette/mocap/mocap.h"

#include "euler.h"

namespace pirouette::mocap {

using namespace body;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

Matrix3d alignment(const Vector3d &boneModel, const Vector3d &hingeModel, const Vector3d &boneSrc,
		   const Vector3d &hingeSrc)
{
	Matrix3d m, s;
	m.col(0) = boneModel;
	m.col(1) = hingeModel;
	m.col(2) = boneModel.cross(hingeModel);
	s.col(0) = boneSrc;
	s.col(1) = hingeSrc;
	s.col(2) = boneSrc.cross(hingeSrc);
	return s * m.transpose();
}

Matrix3d frameFromXY(Vector3d x, Vector3d y)
{
	x.normalize();
	y = (y - y.dot(x) * x).normalized();
	Matrix3d a;
	a.col(0) = x;
	a.col(1) = y;
	a.col(2) = x.cross(y);
	return a;
}

double hingeAngle(const Matrix3d &rel, const Vector3d &axis)
{
	const Quaterniond q(rel);
	return 2.0 * std::atan2(q.vec().dot(axis), q.w());
}

// Principal rotation axis of a hinge from the relative rotations, sign chosen
// so that the dominant motion is positive (flexion); `fallback` if no motion.
Vector3d estimateHinge(const std::vector<Quaterniond> &rel, const Vector3d &fallback)
{
	Matrix3d s = Matrix3d::Zero();
	for (const Quaterniond &q : rel) {
		const Vector3d w = logMap(q);
		s += w * w.transpose();
	}
	if (rel.empty() || s.trace() / double(rel.size()) < 1e-6)
		return fallback.normalized();
	Eigen::SelfAdjointEigenSolver<Matrix3d> es(s);
	Vector3d a = es.eigenvectors().col(2);
	double sum = 0;
	for (const Quaterniond &q : rel)
		sum += logMap(q).dot(a);
	return sum < 0 ? Vector3d(-a) : a;
}

Vector3d dofAxis(int d) { return double(kDofs[d].sign) * Vector3d::Unit(kDofs[d].axis); }

} // namespace

void jointAngles(Segment segment, const Matrix3d &local, const std::array<double, kNumDof> &prev,
		 std::array<double, kNumDof> &theta)
{
	if (kSegments[segment].dofCount != 3)
		throw std::invalid_argument(std::string("jointAngles: segment '") + kSegments[segment].name +
					    "' has no 3-DOF joint");
	const int d0 = kSegments[segment].firstDof;
	Vector3d pr, lo, hi; // in the chain's angles (θ times the DOF's sign)
	for (int c = 0; c < 3; ++c) {
		const DofInfo &k = kDofs[d0 + c];
		pr[c] = prev[size_t(d0 + c)] * k.sign;
		lo[c] = k.sign > 0 ? double(k.minRad) : -double(k.maxRad);
		hi[c] = k.sign > 0 ? double(k.maxRad) : -double(k.minRad);
	}
	const Vector3d e =
		detail::eulerDecompose(local, kDofs[d0].axis, kDofs[d0 + 1].axis, kDofs[d0 + 2].axis, pr, lo, hi);
	for (int c = 0; c < 3; ++c)
		theta[size_t(d0 + c)] = e[c] * kDofs[d0 + c].sign;
}

Matrix3d jointRotation(Segment segment, const std::array<double, kNumDof> &theta)
{
	Matrix3d r = Matrix3d::Identity();
	for (int c = 0; c < kSegments[segment].dofCount; ++c) {
		const int d = kSegments[segment].firstDof + c;
		r = r * axisRotation<double>(kDofs[d].axis, kDofs[d].sign * theta[size_t(d)]);
	}
	return r;
}

double hingeIntoLimits(int dof, double angle, double prev)
{
	return detail::intoWindow(angle, kDofs[dof].minRad, kDofs[dof].maxRad, prev);
}

Retargeted retarget(const Clip &clip)
{
	const Skeleton &skel = clip.skeleton;
	const auto map = mapEvalJoints(skel);
	for (int j = 0; j < kNumEvalJoints; ++j)
		if (map[j] < 0)
			throw std::runtime_error(clip.path + ": the skeleton has no joint for the evaluation joint '" +
						 kEvalJointNames[j] + "' (see docs/mocap.md for the names looked for)");
	const int nodeTorso = skel.joints[size_t(map[JThorax])].parent;
	if (nodeTorso < 0)
		throw std::runtime_error(clip.path + ": the thorax joint has no parent");
	const int F = clip.frames;
	if (F <= 0)
		throw std::runtime_error(clip.path + ": no frames");

	// Rest pose.
	const size_t nj = skel.joints.size();
	std::vector<Vector3d> p0(nj);
	for (size_t i = 0; i < nj; ++i)
		p0[i] = skel.joints[i].parent < 0 ? Vector3d::Zero()
						  : Vector3d(p0[size_t(skel.joints[i].parent)] + skel.joints[i].offset);
	auto P = [&](int ej) {
		return p0[size_t(map[ej])];
	};

	// Source nodes whose rotation drives each model segment.
	enum { NPel, NTor, NLUp, NLFo, NRUp, NRFo, NLTh, NLSh, NRTh, NRSh, NCount };
	const int node[NCount] = {
		0,          nodeTorso,   map[JLShoulder], map[JLElbow], map[JRShoulder], map[JRElbow],
		map[JLHip], map[JLKnee], map[JRHip],      map[JRKnee]
	};

	Retargeted out;
	out.fps = clip.fps;
	out.sourceJoints.resize(static_cast<size_t>(F));
	std::vector<std::array<Quaterniond, NCount>> g(static_cast<size_t>(F));
	std::vector<Quaterniond> relLK(static_cast<size_t>(F)), relRK(static_cast<size_t>(F)),
		relLE(static_cast<size_t>(F)), relRE(static_cast<size_t>(F));
	{
		std::vector<Vector3d> pos;
		std::vector<Quaterniond> rot;
		for (int f = 0; f < F; ++f) {
			sourceGlobals(clip, f, pos, rot);
			for (int j = 0; j < kNumEvalJoints; ++j)
				out.sourceJoints[size_t(f)][j] = pos[size_t(map[j])];
			for (int n = 0; n < NCount; ++n)
				g[size_t(f)][n] = rot[size_t(node[n])];
			relLK[size_t(f)] = g[size_t(f)][NLTh].conjugate() * g[size_t(f)][NLSh];
			relRK[size_t(f)] = g[size_t(f)][NRTh].conjugate() * g[size_t(f)][NRSh];
			relLE[size_t(f)] = g[size_t(f)][NLUp].conjugate() * g[size_t(f)][NLFo];
			relRE[size_t(f)] = g[size_t(f)][NRUp].conjugate() * g[size_t(f)][NRFo];
		}
	}

	// Alignments (model canonical frame -> source rest frame).
	const Matrix3d aPel = frameFromXY(P(JLHip) - P(JRHip), P(JThorax) - P(JPelvis));
	const Matrix3d aTor = frameFromXY(P(JLShoulder) - P(JRShoulder), P(JThorax) - P(JPelvis));
	auto limbAlign = [&](int top, int mid, int hingeDof, const Vector3d &boneModel,
			     const std::vector<Quaterniond> &rel, const Matrix3d &fallbackFrame) {
		const Vector3d hm = dofAxis(hingeDof);
		const Vector3d d = (p0[size_t(map[mid])] - p0[size_t(map[top])]).normalized();
		Vector3d a = estimateHinge(rel, fallbackFrame * hm);
		a = a - a.dot(d) * d;
		if (a.norm() < 1e-6) // hinge along the bone: degenerate, use the fallback
			a = fallbackFrame * hm - (fallbackFrame * hm).dot(d) * d;
		return alignment(boneModel, hm, d, a.normalized());
	};
	const int kLE = dofIndex("l_elbow"), kRE = dofIndex("r_elbow"), kLK = dofIndex("l_knee"),
		  kRK = dofIndex("r_knee");
	const Matrix3d aLUp = limbAlign(JLShoulder, JLElbow, kLE, Vector3d(1, 0, 0), relLE, aTor);
	const Matrix3d aRUp = limbAlign(JRShoulder, JRElbow, kRE, Vector3d(-1, 0, 0), relRE, aTor);
	const Matrix3d aLTh = limbAlign(JLHip, JLKnee, kLK, Vector3d(0, -1, 0), relLK, aPel);
	const Matrix3d aRTh = limbAlign(JRHip, JRKnee, kRK, Vector3d(0, -1, 0), relRK, aPel);

	// Segment rotations per frame (model canonical frames).
	struct Rots {
		Matrix3d pel, tor, lup, rup, lth, rth;
	};
	std::vector<Rots> rots(static_cast<size_t>(F));
	for (int f = 0; f < F; ++f) {
		const auto &q = g[size_t(f)];
		rots[size_t(f)] = { q[NPel].toRotationMatrix() * aPel, q[NTor].toRotationMatrix() * aTor,
				    q[NLUp].toRotationMatrix() * aLUp, q[NRUp].toRotationMatrix() * aRUp,
				    q[NLTh].toRotationMatrix() * aLTh, q[NRTh].toRotationMatrix() * aRTh };
	}

	// θ per frame from the segment rotations.
	out.poses.resize(static_cast<size_t>(F));
	auto decomposeAll = [&]() {
		Pose<double> prev;
		for (int f = 0; f < F; ++f) {
			const Rots &r = rots[size_t(f)];
			Pose<double> &pose = out.poses[size_t(f)];
			pose.root = Quaterniond(r.pel).normalized();
			pose.rootPos = clip.rootPos[size_t(f)];
			auto set3 = [&](Segment s, const Matrix3d &local) {
				jointAngles(s, local, prev.theta, pose.theta);
			};
			set3(Torso, r.pel.transpose() * r.tor);
			set3(LUpperArm, r.tor.transpose() * r.lup);
			set3(RUpperArm, r.tor.transpose() * r.rup);
			set3(LThigh, r.pel.transpose() * r.lth);
			set3(RThigh, r.pel.transpose() * r.rth);
			auto hinge = [&](int d, const Matrix3d &a, const Quaterniond &rel) {
				const double t = hingeAngle(a.transpose() * rel.toRotationMatrix() * a, dofAxis(d));
				pose.theta[size_t(d)] = hingeIntoLimits(d, t, prev.theta[size_t(d)]);
			};
			hinge(kLE, aLUp, relLE[size_t(f)]);
			hinge(kRE, aRUp, relRE[size_t(f)]);
			hinge(kLK, aLTh, relLK[size_t(f)]);
			hinge(kRK, aRTh, relRK[size_t(f)]);
			if (f > 0 && pose.root.dot(prev.root) < 0)
				pose.root.coeffs() = -pose.root.coeffs();
			prev = pose;
		}
	};

	// Offsets: linear least squares over (a subsample of) the frames.
	// Unknown blocks: segment offsets, then thorax and head joint offsets.
	static constexpr Segment kFit[] = { Torso,  LUpperArm, LForearm, LHand,  RUpperArm, RForearm, RHand,
					    LThigh, LShin,     LFoot,    RThigh, RShin,     RFoot };
	constexpr int nSeg = int(sizeof(kFit) / sizeof(kFit[0]));
	constexpr int bThorax = nSeg, bHead = nSeg + 1, nBlocks = nSeg + 2, nU = 3 * nBlocks;
	int blockOf[kNumSegments];
	std::fill(std::begin(blockOf), std::end(blockOf), -1);
	for (int b = 0; b < nSeg; ++b)
		blockOf[kFit[b]] = b;
	blockOf[Head] = bThorax; // the head hangs at the thorax joint

	// Prior from the rest pose (model frames: at source rest R_s = A_s).
	Eigen::VectorXd u0(nU);
	auto setPrior = [&](int b, const Matrix3d &frame, const Vector3d &v) {
		u0.segment<3>(3 * b) = frame.transpose() * v;
	};
	setPrior(blockOf[Torso], aPel, p0[size_t(nodeTorso)] - P(JPelvis));
	setPrior(blockOf[LUpperArm], aTor, P(JLShoulder) - p0[size_t(nodeTorso)]);
	setPrior(blockOf[RUpperArm], aTor, P(JRShoulder) - p0[size_t(nodeTorso)]);
	setPrior(blockOf[LForearm], aLUp, P(JLElbow) - P(JLShoulder));
	setPrior(blockOf[LHand], aLUp, P(JLWrist) - P(JLElbow));
	setPrior(blockOf[RForearm], aRUp, P(JRElbow) - P(JRShoulder));
	setPrior(blockOf[RHand], aRUp, P(JRWrist) - P(JRElbow));
	setPrior(blockOf[LThigh], aPel, P(JLHip) - P(JPelvis));
	setPrior(blockOf[RThigh], aPel, P(JRHip) - P(JPelvis));
	setPrior(blockOf[LShin], aLTh, P(JLKnee) - P(JLHip));
	setPrior(blockOf[LFoot], aLTh, P(JLAnkle) - P(JLKnee));
	setPrior(blockOf[RShin], aRTh, P(JRKnee) - P(JRHip));
	setPrior(blockOf[RFoot], aRTh, P(JRAnkle) - P(JRKnee));
	setPrior(bThorax, aTor, P(JThorax) - p0[size_t(nodeTorso)]);
	setPrior(bHead, aTor, P(JHead) - P(JThorax));

	const BodyModel zero{};
	const int stride = std::max(1, F / 2000);
	Eigen::VectorXd u = u0;
	auto fitOffsets = [&]() {
		Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(nU, nU);
		Eigen::VectorXd atb = Eigen::VectorXd::Zero(nU);
		int used = 0;
		std::array<BoneFrame<double>, kNumSegments> bf;
		for (int f = 0; f < F; f += stride, ++used) {
			boneFrames(zero, out.poses[size_t(f)], bf);
			for (int j = 1; j < kNumEvalJoints; ++j) {
				Eigen::Matrix<double, 3, nU> m = Eigen::Matrix<double, 3, nU>::Zero();
				const int s = kEvalJointSegment[j];
				if (j == JThorax)
					m.block<3, 3>(0, 3 * bThorax) += bf[s].rotation;
				if (j == JHead)
					m.block<3, 3>(0, 3 * bHead) += bf[s].rotation;
				for (int c = s; c != Pelvis; c = kSegments[c].parent)
					m.block<3, 3>(0, 3 * blockOf[c]) += bf[kSegments[c].parent].rotation;
				const Vector3d r = out.sourceJoints[size_t(f)][j] - out.poses[size_t(f)].rootPos;
				ata.noalias() += m.transpose() * m;
				atb.noalias() += m.transpose() * r;
			}
		}
		const double lambda = 1e-3 * used;
		ata.diagonal().array() += lambda;
		atb += lambda * u0;
		u = ata.ldlt().solve(atb);
	};

	// Alternate: θ from rotations, offsets by least squares, then the torso
	// rotation that best places thorax, shoulders and head about the spine
	// pivot (Kabsch), since one spine joint stands in for three source ones.
	decomposeAll();
	fitOffsets();
	for (int it = 0; it < 3; ++it) {
		const Vector3d pivot = u.segment<3>(3 * blockOf[Torso]);
		const Vector3d tThorax = u.segment<3>(3 * bThorax);
		const Vector3d local[4] = { tThorax, u.segment<3>(3 * blockOf[LUpperArm]),
					    u.segment<3>(3 * blockOf[RUpperArm]), tThorax + u.segment<3>(3 * bHead) };
		const int joint[4] = { JThorax, JLShoulder, JRShoulder, JHead };
		for (int f = 0; f < F; ++f) {
			Rots &r = rots[size_t(f)];
			const Vector3d o = clip.rootPos[size_t(f)] + r.pel * pivot;
			// Rotation about the fixed pivot (orthogonal Procrustes, no centring).
			Matrix3d h = Matrix3d::Zero();
			for (int k = 0; k < 4; ++k)
				h += (out.sourceJoints[size_t(f)][joint[k]] - o) * local[k].transpose();
			Eigen::JacobiSVD<Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
			Matrix3d d = Matrix3d::Identity();
			if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0)
				d(2, 2) = -1;
			r.tor = svd.matrixU() * d * svd.matrixV().transpose();
		}
		decomposeAll();
		fitOffsets();
	}

	BodyModel &m = out.model;
	m = defaultBodyModel(); // radii
	for (int b = 0; b < nSeg; ++b)
		m.offset[kFit[b]] = u.segment<3>(3 * b);
	for (auto &jo : m.jointOffset)
		jo.setZero();
	m.jointOffset[JThorax] = u.segment<3>(3 * bThorax);
	m.jointOffset[JHead] = u.segment<3>(3 * bHead);
	m.offset[Head] = m.jointOffset[JThorax];
	m.offset[Pelvis].setZero();
	// Tips for rendering: the next joint down the chain; hands and feet reach
	// to the farthest source point below the wrist/ankle (finger/toe end).
	m.tip[Pelvis] = m.offset[Torso];
	m.tip[Torso] = m.jointOffset[JThorax];
	m.tip[Head] = m.jointOffset[JHead];
	m.tip[LUpperArm] = m.offset[LForearm];
	m.tip[LForearm] = m.offset[LHand];
	m.tip[RUpperArm] = m.offset[RForearm];
	m.tip[RForearm] = m.offset[RHand];
	m.tip[LThigh] = m.offset[LShin];
	m.tip[LShin] = m.offset[LFoot];
	m.tip[RThigh] = m.offset[RShin];
	m.tip[RShin] = m.offset[RFoot];
	auto farthest = [&](int root) {
		Vector3d best = p0[size_t(root)];
		for (size_t i = 0; i < nj; ++i) {
			int a = int(i);
			while (a >= 0 && a != root)
				a = skel.joints[size_t(a)].parent;
			if (a == root && (p0[i] - p0[size_t(root)]).norm() > (best - p0[size_t(root)]).norm())
				best = p0[i];
		}
		return Vector3d(best - p0[size_t(root)]);
	};
	auto tipOr = [](const Vector3d &t, const Vector3d &fallback) {
		return t.norm() > 20.0 ? t : fallback;
	};
	m.tip[LHand] = tipOr(aLUp.transpose() * farthest(map[JLWrist]), 0.35 * m.offset[LHand]);
	m.tip[RHand] = tipOr(aRUp.transpose() * farthest(map[JRWrist]), 0.35 * m.offset[RHand]);
	m.tip[LFoot] = tipOr(aLTh.transpose() * farthest(map[JLAnkle]), Vector3d(0, -60, 150));
	m.tip[RFoot] = tipOr(aRTh.transpose() * farthest(map[JRAnkle]), Vector3d(0, -60, 150));

	// Residual.
	FkResult<double> fk;
	double sum = 0, mx = 0;
	out.jointMeanMm.fill(0);
	out.jointMaxMm.fill(0);
	for (int f = 0; f < F; ++f) {
		forwardKinematics(m, out.poses[size_t(f)], fk);
		for (int j = 0; j < kNumEvalJoints; ++j) {
			const double e = (fk.joints[j] - out.sourceJoints[size_t(f)][j]).norm();
			out.jointMeanMm[j] += e;
			out.jointMaxMm[j] = std::max(out.jointMaxMm[j], e);
			sum += e;
			mx = std::max(mx, e);
		}
	}
	for (double &v : out.jointMeanMm)
		v /= F;
	out.residualMeanMm = sum / (double(F) * kNumEvalJoints);
	out.residualMaxMm = mx;
	return out;
}

} // namespace pirouette::mocap
