// SPDX-License-Identifier: Apache-2.0
#include "loop_replay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <unordered_map>

#include "pirouette/common/monotonic.h"
#include "pirouette/core/model_adapter.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/image_file.h"
#include "pirouette/replay/replay.h"

namespace pirouette::cli {

namespace {

class CollectSink : public hal::PoseSink
{
public:
	std::vector<hal::PoseMessage> poses;
	const char *name() const override { return "collect"; }
	Status publish(const hal::PoseMessage &p) override
	{
		poses.push_back(p); // host tool: the vector is reserved up front
		return Status::ok();
	}
};

// Evaluation hooks around the pipeline: forced losses at given recording
// frames (re-acquisition measurements) and the optional ground-truth start.
class EvalHooks : public firmware::FrameProcessor
{
public:
	firmware::TrackingPipeline *inner = nullptr;
	const std::unordered_map<uint64_t, uint64_t> *seqToFrame = nullptr;
	std::vector<uint64_t> frames; // forced losses (TrackingPipeline::forceLoss)
	// Ground-truth start: seed the pipeline at this recording frame, once.
	bool seedPending = false;
	uint64_t seedFrame = 0;
	core::RootHint seedHint;
	// Fitted blob centres of every tracked frame, by recording frame
	// (TrackRunOptions::blobErrors; evaluation only, outside the stage times).
	bool keepFits = false;
	// TrackRunOptions::oracleEvidence: the true blobs by frame - background.
	const std::vector<evidence::BlobMixture> *oracle = nullptr;
	int64_t backgroundFrames = 0;
	std::unordered_map<uint64_t, std::array<Eigen::Vector3f, evidence::kMaxBlobs>> fits;
	Status process(const firmware::FrameInput &in, hal::PoseMessage &out, firmware::StageTimes &t) override
	{
		auto it = seqToFrame->find(in.triggerSeq);
		if (it != seqToFrame->end()) {
			if (std::find(frames.begin(), frames.end(), it->second) != frames.end())
				inner->forceLoss();
			if (seedPending && it->second == seedFrame) {
				inner->seed(seedHint);
				seedPending = false;
			}
		}
		const evidence::BlobMixture *o = nullptr;
		if (oracle && it != seqToFrame->end()) {
			const int64_t k = int64_t(it->second) - backgroundFrames;
			if (k >= 0 && k < int64_t(oracle->size()))
				o = &(*oracle)[size_t(k)];
		}
		inner->overrideCandidate(o);
		Status s = inner->process(in, out, t);
		if (s && keepFits && it != seqToFrame->end() && (out.status & hal::kPoseTracking)) {
			const evidence::BlobMixture &m = inner->evidence().fit.mixture;
			auto &f = fits[it->second];
			for (int j = 0; j < m.count && j < evidence::kMaxBlobs; ++j)
				f[size_t(j)] = m.mean[size_t(j)];
		}
		return s;
	}
};

// The blob centres of a pose on a body (what the fit is started from).
void blobCentres(const body::BodyModelF &body, const body::Pose<float> &p, const evidence::AppearanceModel &app,
		 evidence::BlobMixture &out)
{
	std::array<body::BoneFrame<float>, body::kNumSegments> bones;
	body::boneFrames(body, p, bones);
	std::array<evidence::BoneFrame, body::kNumSegments> eb;
	for (int i = 0; i < body::kNumSegments; ++i) {
		eb[size_t(i)].rotation = bones[size_t(i)].rotation;
		eb[size_t(i)].origin = bones[size_t(i)].origin;
	}
	app.generate(eb, out);
}

double nowSeconds() { return double(common::monotonicNs()) * 1e-9; }

} // namespace

bool parseCalibrationParam(const char *text, firmware::VisitorCalibrationConfig &c, std::string *error)
{
	const std::string t = text;
	const size_t eq = t.find('=');
	const std::string name = t.substr(0, eq);
	char *end = nullptr;
	const float v = eq == std::string::npos ? NAN : strtof(t.c_str() + eq + 1, &end);
	if (eq == std::string::npos || end == t.c_str() + eq + 1 || *end || !std::isfinite(v)) {
		*error = "--calibration " + t + ": expected NAME=NUMBER";
		return false;
	}
	const int iv = int(std::clamp(v, -1e6f, 1e6f)); // init() refuses what is out of range
	if (name == "rounds")
		c.rounds = iv;
	else if (name == "frames_per_round")
		c.framesPerRound = iv;
	else if (name == "skip_frames")
		c.skipFrames = iv;
	else if (name == "min_quality")
		c.minQuality = v;
	else if (name == "min_support")
		c.minSupport = v;
	else if (name == "ridge_mm2")
		c.solver.ridgeMm2 = v;
	else if (name == "alternations")
		c.solver.alternations = iv;
	else if (name == "pose_iterations")
		c.solver.poseIterations = iv;
	else if (name == "pose_prior")
		c.solver.posePriorMmPerRad = v;
	else if (name == "min_scale")
		c.solver.minScale = v;
	else if (name == "max_scale")
		c.solver.maxScale = v;
	else {
		*error = "--calibration " + t +
			 ": unknown name (rounds, frames_per_round, skip_frames, min_quality, min_support, ridge_mm2, "
			 "alternations, pose_iterations, pose_prior, min_scale, max_scale)";
		return false;
	}
	return true;
}

// Root hint from one ground-truth frame: pelvis position, and the heading
// that turns the model's rest-pose hip axis (left hip - right hip) onto the
// ground truth's, about the vertical (Y up).
core::RootHint hintFromGroundTruth(const body::BodyModelF &body, const replay::GroundTruthFrame &g)
{
	core::RootHint h;
	body::FkResult<float> fk;
	body::forwardKinematics(body, body::Pose<float>{}, fk);
	const Eigen::Vector3f a = fk.joints[body::JLHip] - fk.joints[body::JRHip];
	const auto &l = g.jointsMm[body::JLHip], &r = g.jointsMm[body::JRHip];
	const double bx = l[0] - r[0], bz = l[2] - r[2];
	const float yaw = std::atan2(a.z(), a.x()) - float(std::atan2(bz, bx));
	h.rootQuat[0] = std::cos(0.5f * yaw);
	h.rootQuat[2] = std::sin(0.5f * yaw);
	for (int c = 0; c < 3; ++c)
		h.rootPos[c] = float(g.jointsMm[body::JPelvis][size_t(c)]);
	h.posSigmaMm = 30.f;
	h.yawSigmaRad = 0.1f;
	return h;
}

namespace {

// TrackRunOptions::blobErrors: the true blobs as the evidence floor has them
// (groundtruth.bvh retargeted, default shapes on the rendered subject's
// body), against the frame's fit and the estimate's blobs (the tracker's
// body and blob shapes).
// The true blobs of every ground-truth pose, as the evidence floor has them
// (groundtruth.bvh retargeted, default shapes on the rendered subject's
// body), index = recording frame - background frames.
bool trueBlobs(const std::string &recordingDir, std::vector<evidence::BlobMixture> &out, std::string *error)
{
	mocap::Retargeted truth;
	try {
		mocap::LoadOptions lo;
		lo.bvhUnitMm = 1.0; // written by `pirouette sim render` in mm
		truth = mocap::retarget(mocap::loadBvh(recordingDir + "/groundtruth.bvh", lo));
	} catch (const std::exception &e) {
		*error = recordingDir + "/groundtruth.bvh: " + e.what();
		return false;
	}
	const body::BodyModelF trueBody = truth.model.cast<float>();
	std::array<evidence::BlobShape, evidence::kMaxBlobs> trueShapes;
	const int nb = core::defaultBlobShapes(trueBody, trueShapes);
	evidence::AppearanceModel trueApp;
	if (Status s = trueApp.init({ trueShapes.data(), size_t(nb) }, body::kNumSegments); !s) {
		*error = std::string("blob shapes: ") + s.message();
		return false;
	}
	out.resize(truth.poses.size());
	for (size_t k = 0; k < truth.poses.size(); ++k)
		blobCentres(trueBody, truth.poses[k].cast<float>(), trueApp, out[k]);
	return true;
}

// TrackRunOptions::blobErrors: the true blobs against the frame's fit and the
// estimate's blobs (the tracker's body and blob shapes).
bool blobErrors(const replay::Recording &rec, const firmware::TrackerBundle &bundle,
		const std::vector<evidence::BlobMixture> &truth, TrackRunResult &out,
		const std::unordered_map<uint64_t, std::array<Eigen::Vector3f, evidence::kMaxBlobs>> &fits,
		std::string *error)
{
	evidence::AppearanceModel estApp;
	if (Status s = estApp.init(bundle.blobShapes(), body::kNumSegments); !s) {
		*error = std::string("blob shapes: ") + s.message();
		return false;
	}
	const int nb = truth.empty() ? 0 : truth.front().count;
	if (estApp.blobCount() != nb) {
		*error = "--blob-errors: the model's blobs are not one per segment";
		return false;
	}
	out.blobErrors.assign(size_t(nb), BlobErrorRow{});
	for (int j = 0; j < nb; ++j)
		out.blobErrors[size_t(j)].segment = int(truth.front().bone[size_t(j)]);
	const int bg = rec.backgroundFrames();
	out.blobErrorFrames = 0;
	for (const TrackedFrame &t : out.frames) {
		const auto f = fits.find(t.frame);
		const int k = int(t.frame) - bg;
		if (!t.tracked || f == fits.end() || k < 0 || k >= int(truth.size()))
			continue;
		const evidence::BlobMixture &want = truth[size_t(k)];
		evidence::BlobMixture est;
		blobCentres(out.body, t.pose, estApp, est);
		for (int j = 0; j < nb; ++j) {
			const Eigen::Vector3f &fit = f->second[size_t(j)];
			BlobErrorRow &r = out.blobErrors[size_t(j)];
			r.fitMm += double((fit - want.mean[size_t(j)]).norm());
			r.estimateMm += double((est.mean[size_t(j)] - want.mean[size_t(j)]).norm());
			r.estimateToFitMm += double((est.mean[size_t(j)] - fit).norm());
		}
		out.blobErrorFrames++;
	}
	for (BlobErrorRow &r : out.blobErrors) {
		const double n = std::max(1, out.blobErrorFrames);
		r.fitMm /= n;
		r.estimateMm /= n;
		r.estimateToFitMm /= n;
	}
	return true;
}

} // namespace

bool runTrackOnRecording(const TrackRunOptions &opt, TrackRunResult &out, std::string *error)
{
	replay::Recording rec;
	if (Status s = rec.open(opt.recordingDir, error); !s)
		return false;
	const common::Rig &rig = rec.rig();
	firmware::TrackerBundle bundle;
	if (Status s = bundle.build(opt.modelPath, float(rig.frameRateHz), opt.tracker, error); !s)
		return false;
	out.fps = rig.frameRateHz;
	out.trackerName = bundle.tracker->name();
	out.particles = bundle.tracker->particleCount();

	// The silhouette evidence tells a person from a shadow by colour
	// (chromatic distortion): in grey images every darker pixel is a shadow
	// and no frame would be tracked. Refused here, with the reason.
	for (int c = 0; c < rec.cameraCount(); ++c)
		for (const replay::RecordingRow &r : rec.rows()) {
			if (r.dropped[size_t(c)])
				continue;
			replay::PngInfo info;
			if (replay::probePng(rec.imagePath(c, r.frame), info, nullptr) && info.grey) {
				*error = rec.imagePath(c, r.frame) +
					 ": grey (1-channel) image: the silhouette evidence needs colour to tell the "
					 "subject from shadows; record or convert camera " +
					 std::to_string(c) + " to 8-bit RGB";
				return false;
			}
			break;
		}

	replay::MonotonicClock clock;
	replay::ReplaySession session(rec, clock, replay::Timing::AsFastAsPossible);
	std::array<hal::Camera *, firmware::kMaxCameras> cams{};
	const int nc = session.cameraCount();
	if (nc > firmware::kMaxCameras) {
		*error = "recording has more cameras than the frame loop supports";
		return false;
	}
	for (int c = 0; c < nc; ++c) {
		hal::CameraConfig cc;
		cc.width = uint32_t(rig.cameras[size_t(c)].imageWidth);
		cc.height = uint32_t(rig.cameras[size_t(c)].imageHeight);
		cc.format = hal::PixelFormat::Rgb24;
		if (Status s = session.camera(c).configure(cc); !s) {
			*error = std::string("camera ") + std::to_string(c) + ": " + s.message();
			return false;
		}
		(void)session.camera(c).start();
		cams[size_t(c)] = &session.camera(c);
	}
	(void)session.trigger().configure(hal::TriggerConfig{});
	(void)session.trigger().start();

	if (opt.bodyFromGroundTruth) {
		try {
			mocap::LoadOptions lo;
			lo.bvhUnitMm = 1.0; // written by `pirouette sim render` in mm
			bundle.body = mocap::retarget(mocap::loadBvh(opt.recordingDir + "/groundtruth.bvh", lo))
					      .model.cast<float>();
		} catch (const std::exception &e) {
			*error = opt.recordingDir + "/groundtruth.bvh: " + e.what();
			return false;
		}
		bundle.blobCount = core::defaultBlobShapes(bundle.body, bundle.shapes);
	}
	out.body = out.initialBody = bundle.body;
	firmware::TrackingPipeline pipeline;
	// The stage times (the suite's "evidence + core ms") in this thread's
	// CPU time: the frame budget is CPU time on one core, and wall clock on
	// a shared machine counts the other processes' time too.
	struct ThreadCpuClock final : hal::Clock {
		int64_t nowNs() const override
		{
			timespec ts{};
			clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
			return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
		}
		void sleepUntilNs(int64_t) override {}
	} cpuClock;
	firmware::PipelineConfig pc;
	pc.scorer = bundle.scorer;
	pc.calibration = opt.calibration;
	if (Status s = pipeline.init(rig, bundle.body, bundle.blobShapes(), *bundle.tracker, cpuClock, pc); !s) {
		*error = std::string("pipeline: ") + s.message();
		return false;
	}
	std::unordered_map<uint64_t, uint64_t> seqToFrame;
	int background = 0;
	std::unordered_map<uint64_t, bool> isBackground; // by recording frame
	for (const replay::RecordingRow &r : rec.rows()) {
		seqToFrame[r.triggerSeq] = r.frame;
		isBackground[r.frame] = r.background;
		background += r.background ? 1 : 0;
	}
	std::vector<replay::GroundTruthFrame> gt;
	std::string gtError;
	const bool haveGt = bool(rec.loadGroundTruth(body::kEvalJointNames, gt, &gtError));
	if (opt.initFromGroundTruth && (!haveGt || gt.empty())) {
		*error = opt.recordingDir + ": --init-from-groundtruth needs groundtruth.csv (" + gtError + ")";
		return false;
	}
	EvalHooks forced;
	forced.inner = &pipeline;
	if (opt.initFromGroundTruth)
		for (const replay::GroundTruthFrame &g : gt)
			if (g.present[body::JPelvis] && g.present[body::JLHip] && g.present[body::JRHip]) {
				forced.seedPending = true;
				forced.seedFrame = g.frame;
				forced.seedHint = hintFromGroundTruth(bundle.body, g);
				if (opt.initYawOffsetRad != 0.f) {
					// About the vertical: q' = (cos a/2, 0, sin a/2, 0) * q.
					float *q = forced.seedHint.rootQuat;
					const float c = std::cos(0.5f * opt.initYawOffsetRad);
					const float sn = std::sin(0.5f * opt.initYawOffsetRad);
					const float w = c * q[0] - sn * q[2], x = c * q[1] + sn * q[3];
					const float y = c * q[2] + sn * q[0], z = c * q[3] - sn * q[1];
					q[0] = w, q[1] = x, q[2] = y, q[3] = z;
				}
				break;
			}
	forced.seqToFrame = &seqToFrame;
	forced.frames = opt.forceLossFrames;
	forced.keepFits = opt.blobErrors;
	std::vector<evidence::BlobMixture> truthBlobs;
	if ((opt.blobErrors || opt.oracleEvidence) && !trueBlobs(opt.recordingDir, truthBlobs, error))
		return false;
	if (opt.oracleEvidence) {
		forced.oracle = &truthBlobs;
		forced.backgroundFrames = rec.backgroundFrames();
	}
	if (opt.blobErrors)
		forced.fits.reserve(rec.rows().size());

	CollectSink sink;
	sink.poses.reserve(rec.rows().size() + 8);
	hal::PoseSink *sinks[1] = { &sink };
	firmware::FrameLoop loop;
	firmware::LoopConfig lc;
	lc.frameSet.matchByTime = false; // as fast as possible: take frames in order
	lc.frameSet.edgeTimeoutNs = 200'000'000;
	if (Status s = loop.init(session.trigger(), cams.data(), nc, clock, clock, forced, sinks, 1, lc); !s) {
		*error = std::string("frame loop: ") + s.message();
		return false;
	}
	const double t0 = nowSeconds();
	const size_t limit = opt.maxFrames > 0 ? size_t(background + opt.maxFrames) : rec.rows().size();
	while (sink.poses.size() < limit) {
		const Status s = loop.runOnce();
		if (s.code() == -ENODATA)
			break;
		if (opt.verbose && loop.counters().frames % 50 == 0 && s)
			fprintf(stderr, "  frame %llu, %s, tracked %llu, lost %llu\n",
				(unsigned long long)loop.counters().frames,
				pipeline.tracking() ? "tracking" : "not tracking",
				(unsigned long long)pipeline.counters().trackedFrames,
				(unsigned long long)pipeline.counters().lostFrames);
	}
	out.wallSeconds = nowSeconds() - t0;
	std::string firstBad;
	for (int c = 0; c < nc; ++c) {
		out.imagesRead += session.camera(c).goodImages();
		out.imagesRefused += session.camera(c).badImages();
		if (firstBad.empty())
			firstBad = session.camera(c).firstError();
	}
	if (out.imagesRead == 0) {
		*error = opt.recordingDir + ": no image could be read (" + std::to_string(out.imagesRefused) +
			 " refused" + (firstBad.empty() ? std::string(")") : "; first: " + firstBad + ")");
		return false;
	}
	out.loop = loop.counters();
	out.pipeline = pipeline.counters();
	out.body = pipeline.body();
	out.calibrationRounds = pipeline.calibration().roundsDone();
	out.calibrationScales = pipeline.calibration().scales();

	std::unordered_map<uint64_t, size_t> gtIndex;
	for (size_t i = 0; i < gt.size(); ++i)
		gtIndex[gt[i].frame] = i;

	for (const hal::PoseMessage &p : sink.poses) {
		auto it = seqToFrame.find(p.frameSeq);
		if (it == seqToFrame.end())
			continue;
		// Empty-scene frames (flagged in frames.csv) are no tracking frames:
		// the ones after the background is learnt report "no subject".
		if ((p.status & hal::kPoseLearningBackground) || isBackground[it->second])
			continue;
		TrackedFrame t;
		t.frame = it->second;
		t.tracked = (p.status & hal::kPoseTracking) != 0;
		t.outOfModel = (p.status & hal::kPoseOutOfModel) != 0;
		t.confidence = p.confidence;
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			for (int c = 0; c < 3; ++c)
				t.joints[size_t(j)][size_t(c)] = p.jointsMm[j][c];
		for (int j = 0; j < body::kNumDof; ++j)
			t.pose.theta[size_t(j)] = p.jointAnglesRad[j];
		t.pose.root = Eigen::Quaternionf(p.rootQuat[0], p.rootQuat[1], p.rootQuat[2], p.rootQuat[3]);
		t.pose.rootPos = Eigen::Vector3f(p.rootPositionMm[0], p.rootPositionMm[1], p.rootPositionMm[2]);
		if (auto g = gtIndex.find(t.frame); g != gtIndex.end())
			setGroundTruth(t, gt[g->second]);
		scoreFrame(t);
		out.frames.push_back(t);
	}
	summariseAccuracy(out, opt.forceLossFrames);
	if (opt.blobErrors && !blobErrors(rec, bundle, truthBlobs, out, forced.fits, error))
		return false;
	return true;
}

void setGroundTruth(TrackedFrame &t, const replay::GroundTruthFrame &g)
{
	bool all = true;
	for (int j = 0; j < body::kNumEvalJoints; ++j) {
		all = all && g.present[size_t(j)];
		t.gt.joints[size_t(j)] = g.jointsMm[size_t(j)];
	}
	t.hasGroundTruth = all;
	t.gtIncomplete = !all;
}

void scoreFrame(TrackedFrame &t)
{
	t.meanErrorMm = t.maxErrorMm = 0.0;
	// A pose with non-finite joints is no result: not tracked.
	for (const auto &j : t.joints)
		for (float v : j)
			if (t.tracked && !std::isfinite(v)) {
				t.tracked = false;
				t.nonFinite = true;
			}
	if (!t.tracked || !t.hasGroundTruth)
		return;
	double sum = 0, mx = 0;
	for (int j = 0; j < body::kNumEvalJoints; ++j) {
		double d2 = 0;
		for (int c = 0; c < 3; ++c) {
			const double d = double(t.joints[size_t(j)][size_t(c)]) - t.gt.joints[size_t(j)][size_t(c)];
			d2 += d * d;
		}
		sum += std::sqrt(d2);
		mx = std::max(mx, std::sqrt(d2));
	}
	t.meanErrorMm = sum / body::kNumEvalJoints;
	t.maxErrorMm = mx;
	// Heading: the hip axis (left - right) in the floor plane, both ways.
	const double ex = double(t.joints[body::JLHip][0]) - t.joints[body::JRHip][0];
	const double ez = double(t.joints[body::JLHip][2]) - t.joints[body::JRHip][2];
	const double gx = t.gt.joints[body::JLHip][0] - t.gt.joints[body::JRHip][0];
	const double gz = t.gt.joints[body::JLHip][2] - t.gt.joints[body::JRHip][2];
	t.headingErrorDeg =
		std::abs(std::remainder(std::atan2(ez, ex) - std::atan2(gz, gx), 2.0 * M_PI)) * 180.0 / M_PI;
}

void summariseAccuracy(TrackRunResult &r, const std::vector<uint64_t> &forceLossFrames)
{
	r.gtFrames = r.trackedGtFrames = r.lostFrames = 0;
	r.gtIncompleteFrames = r.nonFiniteFrames = 0;
	r.firstIncompleteFrame = -1;
	r.reversedFrames = r.longestReversedRun = r.outOfModelFrames = 0;
	std::vector<double> errors;
	double heading = 0;
	int run = 0;
	for (const TrackedFrame &t : r.frames) {
		r.lostFrames += t.tracked ? 0 : 1;
		r.nonFiniteFrames += t.nonFinite ? 1 : 0;
		if (t.gtIncomplete) {
			if (r.firstIncompleteFrame < 0)
				r.firstIncompleteFrame = int64_t(t.frame);
			r.gtIncompleteFrames++;
		}
		r.outOfModelFrames += t.outOfModel ? 1 : 0;
		if (!t.hasGroundTruth)
			continue;
		r.gtFrames++;
		if (t.tracked) {
			errors.push_back(t.meanErrorMm);
			r.trackedGtFrames++;
			heading += t.headingErrorDeg;
			const bool reversed = t.headingErrorDeg > 90.0;
			r.reversedFrames += reversed ? 1 : 0;
			run = reversed ? run + 1 : 0;
			r.longestReversedRun = std::max(r.longestReversedRun, run);
		}
	}
	r.headingMeanDeg = r.trackedGtFrames ? heading / r.trackedGtFrames : 0.0;
	int over = 0;
	if (!errors.empty()) {
		double s = 0;
		for (double e : errors) {
			s += e;
			over += e > 150.0;
		}
		r.meanErrorMm = s / double(errors.size());
		std::nth_element(errors.begin(), errors.begin() + ptrdiff_t(errors.size() / 2), errors.end());
		r.medianErrorMm = errors[errors.size() / 2];
	} else {
		r.meanErrorMm = r.medianErrorMm = -1.0; // nothing tracked: no error (-1 in summary.json)
	}
	// Frames the tracker did not track count as above 150 mm.
	const int untracked = r.gtFrames - r.trackedGtFrames;
	r.shareOver150 = r.gtFrames ? double(over + untracked) / double(r.gtFrames) : 0.0;
	r.reacquisitionFrames.clear();
	for (uint64_t f : forceLossFrames) {
		int n = -1;
		for (const TrackedFrame &t : r.frames) {
			if (t.frame < f)
				continue;
			if (t.tracked && t.hasGroundTruth && t.meanErrorMm < 150.0) {
				n = int(t.frame - f);
				break;
			}
		}
		r.reacquisitionFrames.push_back(n);
	}
}

std::string jsonNumber(double v, const char *format)
{
	if (!std::isfinite(v))
		return "null";
	char buf[64];
	snprintf(buf, sizeof(buf), format, v);
	return buf;
}

namespace {
// Mean / median error: null when nothing was scored (summariseAccuracy's -1)
// or not finite; errorNote then says why.
std::string errorMm(double v) { return v < 0 ? "null" : jsonNumber(v); }
} // namespace

std::string errorNote(const TrackRunResult &r)
{
	const char *why = nullptr;
	if (r.gtFrames == 0)
		why = "no frame with complete ground truth";
	else if (r.trackedGtFrames == 0)
		why = "no frame with ground truth was tracked";
	else if (!std::isfinite(r.meanErrorMm) || !std::isfinite(r.medianErrorMm))
		why = "non-finite error";
	if (!why)
		return "";
	return std::string("\"error_note\":\"") + why + "\",";
}

std::string summaryJson(const TrackRunOptions &opt, const TrackRunResult &r)
{
	char buf[4096];
	const auto &st = r.loop.stage;
	auto ms = [](const firmware::PerfCounter &c) {
		return c.meanNs() * 1e-6;
	};
	char reacq[512] = "[";
	for (size_t i = 0; i < r.reacquisitionFrames.size() && i < 32; ++i) {
		char one[16];
		snprintf(one, sizeof(one), "%s%d", i ? "," : "", r.reacquisitionFrames[i]);
		strncat(reacq, one, sizeof(reacq) - strlen(reacq) - 2);
	}
	strncat(reacq, "]", sizeof(reacq) - strlen(reacq) - 1);
	snprintf(
		buf, sizeof(buf),
		"{\"recording\":\"%s\",\"model\":\"%s\",\"tracker\":\"%s\",\"particles\":%d,\"seed\":%llu,"
		"\"frames\":%zu,\"gt_frames\":%d,\"tracked_gt_frames\":%d,\"gt_frames_incomplete\":%d,"
		"\"non_finite_frames\":%d,\"joints\":%d,\"mean_error_mm\":%s,"
		"\"median_error_mm\":%s,%s\"share_over_150mm\":%s,\"lost_frames\":%llu,\"reinitialisations\":%llu,"
		"\"heading_flips\":%llu,\"heading_late_flips\":%llu,\"heading_error_deg\":%s,\"reversed_frames\":%d,"
		"\"longest_reversed_run\":%d,\"out_of_model_frames\":%d,\"evidence_floor_mm\":%s,\"model_floor_mm\":%s,"
		"\"images_read\":%llu,\"images_refused\":%llu,"
		"\"reacquisition_frames\":%s,\"wall_seconds\":%.3f,\"fps\":%.2f,"
		"\"ms_predict\":%.3f,\"ms_evidence\":%.3f,\"ms_update\":%.3f,\"ms_frame\":%.3f,\"deadline_misses\":%llu}",
		opt.recordingDir.c_str(), opt.modelPath.c_str(), r.trackerName.c_str(), r.particles,
		(unsigned long long)opt.tracker.seed, r.frames.size(), r.gtFrames, r.trackedGtFrames,
		r.gtIncompleteFrames, r.nonFiniteFrames, body::kNumEvalJoints, errorMm(r.meanErrorMm).c_str(),
		errorMm(r.medianErrorMm).c_str(), errorNote(r).c_str(), jsonNumber(r.shareOver150, "%.4f").c_str(),
		(unsigned long long)r.lostFrames, (unsigned long long)r.pipeline.reinitialisations,
		(unsigned long long)r.pipeline.headingFlips, (unsigned long long)r.pipeline.headingLateFlips,
		r.trackedGtFrames > 0 ? jsonNumber(r.headingMeanDeg, "%.2f").c_str() : "null", r.reversedFrames,
		r.longestReversedRun, r.outOfModelFrames, errorMm(r.evidenceFloorMm).c_str(),
		errorMm(r.modelFloorMm).c_str(), (unsigned long long)r.imagesRead, (unsigned long long)r.imagesRefused,
		reacq, r.wallSeconds, r.wallSeconds > 0 ? double(r.loop.frames) / r.wallSeconds : 0.0,
		ms(st[size_t(firmware::Stage::Predict)]), ms(st[size_t(firmware::Stage::Evidence)]),
		ms(st[size_t(firmware::Stage::Update)]), ms(r.loop.frame), (unsigned long long)r.loop.deadlineMisses);
	return buf;
}

std::string summaryLine(const TrackRunOptions &opt, const TrackRunResult &r)
{
	(void)opt;
	char buf[768];
	const auto &st = r.loop.stage;
	snprintf(
		buf, sizeof(buf),
		"%s, %d particles: %zu frames, %.1f fps (predict %.2f ms, evidence %.2f ms, update %.2f ms per frame); "
		"3-D error over 15 joints: mean %.1f mm, median %.1f mm, %.1f%% of frames > 150 mm; lost %llu frames; "
		"reversed %d frames (longest run %d), %llu heading flips (%llu late)",
		r.trackerName.c_str(), r.particles, r.frames.size(),
		r.wallSeconds > 0 ? double(r.loop.frames) / r.wallSeconds : 0.0,
		st[size_t(firmware::Stage::Predict)].meanNs() * 1e-6,
		st[size_t(firmware::Stage::Evidence)].meanNs() * 1e-6,
		st[size_t(firmware::Stage::Update)].meanNs() * 1e-6, r.meanErrorMm, r.medianErrorMm,
		100.0 * r.shareOver150, (unsigned long long)r.lostFrames, r.reversedFrames, r.longestReversedRun,
		(unsigned long long)r.pipeline.headingFlips, (unsigned long long)r.pipeline.headingLateFlips);
	if (r.meanErrorMm < 0) {
		// No error without a scored frame: say so instead of "-1.0 mm".
		std::string line = buf;
		const size_t at = line.find("3-D error over 15 joints:");
		const size_t end = line.find(';', at);
		if (at != std::string::npos && end != std::string::npos)
			line.replace(at, end - at,
				     std::string("3-D error: none (") +
					     (r.gtFrames == 0 ? "no frame with complete ground truth"
							      : "no frame with ground truth was tracked") +
					     ")");
		return line;
	}
	return buf;
}

} // namespace pirouette::cli
