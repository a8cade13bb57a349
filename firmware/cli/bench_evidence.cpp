// SPDX-License-Identifier: Apache-2.0
// `pirouette bench evidence RECORDING --model M`: how good the image evidence
// can be on a recording. For every subject frame the blob fit (§6.1) starts
// from the TRUE pose (the recording's groundtruth.bvh, the rendered
// subject's own body and default blob shapes), optionally turned by a yaw
// offset; printed: the fit quality (explained x shape, what `lostQuality`
// is compared with) and the distance of the fitted blob centres from the
// true ones. With --yaw 0 this calibrates lostQuality for a rig; with a yaw
// offset it shows how well the quality separates a wrong heading.
// Only the fit's configuration of the model image / defaults is used.

#include "cli/bench_evidence.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pirouette/core/model_adapter.h"
#include "pirouette/evidence/evidence.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/replay.h"

#include "cli/args.h"

namespace pirouette::cli {

bool fitFromTruth(const std::string &recording, const std::vector<float> &yaws, std::vector<FitFromTruth> &result,
		  std::string *error)
{
	result.clear();
	replay::Recording rec;
	if (Status s = rec.open(recording, error); !s)
		return false;
	mocap::Retargeted truth;
	try {
		mocap::LoadOptions lo;
		lo.bvhUnitMm = 1.0; // written by `pirouette sim render` in mm
		truth = mocap::retarget(mocap::loadBvh(recording + "/groundtruth.bvh", lo));
	} catch (const std::exception &e) {
		*error = recording + "/groundtruth.bvh: " + e.what();
		return false;
	}
	const body::BodyModelF body = truth.model.cast<float>();
	std::array<evidence::BlobShape, evidence::kMaxBlobs> shapes;
	const int nb = core::defaultBlobShapes(body, shapes);
	evidence::AppearanceModel app;
	if (Status s = app.init({ shapes.data(), size_t(nb) }, body::kNumSegments); !s) {
		*error = std::string("blob shapes: ") + s.message();
		return false;
	}
	const int bg = rec.backgroundFrames();
	for (const float yaw : yaws) {
		evidence::EvidenceStage stage;
		if (Status s = stage.init(rec.rig(), nb, evidence::EvidenceConfig{}); !s) {
			*error = s.message();
			return false;
		}
		const int nc = rec.cameraCount();
		std::vector<cv::Mat> mats(static_cast<size_t>(nc));
		// True masks (when rendered with them): a second carver and
		// fitter on the same frames.
		bool haveMasks = false;
		for (const replay::RecordingRow &row : rec.rows())
			if (!row.background) {
				haveMasks = std::filesystem::exists(rec.maskPath(0, row.frame));
				break;
			}
		evidence::VoxelCarver truthCarver;
		evidence::VoxelSet truthVoxels;
		evidence::BlobFitter truthFitter;
		if (haveMasks) {
			const evidence::EvidenceConfig ec{};
			if (Status s = truthCarver.init(rec.rig(), ec.voxels); !s) {
				*error = s.message();
				return false;
			}
			truthCarver.initOutput(truthVoxels);
			if (Status s = truthFitter.init(truthVoxels.fit.capacity, ec.fit); !s) {
				*error = s.message();
				return false;
			}
		}
		std::vector<cv::Mat> truthMasks(static_cast<size_t>(nc));
		std::vector<double> missed(size_t(nc), 0.0), extra(size_t(nc), 0.0), truthFg(size_t(nc), 0.0);
		std::array<double, evidence::kMaxBlobs> truthBlobErr{};
		double truthCentreErr = 0;
		std::vector<evidence::ImageView> views(size_t(rec.cameraCount()));
		FitFromTruth r;
		r.yawRad = yaw;
		double centreErr = 0;
		std::array<double, evidence::kMaxBlobs> blobErr{};
		std::array<Eigen::Vector3f, evidence::kMaxBlobs> blobBias;
		blobBias.fill(Eigen::Vector3f::Zero());
		for (const replay::RecordingRow &row : rec.rows()) {
			for (int c = 0; c < rec.cameraCount(); ++c) {
				cv::Mat m = cv::imread(rec.imagePath(c, row.frame), cv::IMREAD_COLOR);
				if (m.empty()) {
					views[size_t(c)] = {};
					continue;
				}
				cv::cvtColor(m, mats[size_t(c)], cv::COLOR_BGR2RGB);
				const cv::Mat &im = mats[size_t(c)];
				views[size_t(c)] = { im.data, im.cols, im.rows, int(im.step) };
			}
			evidence::BlobMixture start, want;
			std::array<Eigen::Matrix3f, body::kNumSegments> wantRot;
			const int k = int(row.frame) - bg;
			const bool subject = !row.background && k >= 0 && k < int(truth.poses.size());
			if (subject) {
				body::Pose<float> p = truth.poses[size_t(k)].cast<float>();
				std::array<body::BoneFrame<float>, body::kNumSegments> bones;
				std::array<evidence::BoneFrame, body::kNumSegments> eb;
				auto generate = [&](evidence::BlobMixture &out) {
					body::boneFrames(body, p, bones);
					for (int i = 0; i < body::kNumSegments; ++i) {
						eb[size_t(i)].rotation = bones[size_t(i)].rotation;
						eb[size_t(i)].origin = bones[size_t(i)].origin;
					}
					app.generate(eb, out);
				};
				generate(want);
				for (int i = 0; i < body::kNumSegments; ++i)
					wantRot[size_t(i)] = eb[size_t(i)].rotation;
				p.root = Eigen::Quaternionf(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY())) * p.root;
				generate(start);
			}
			evidence::EvidenceOutput out;
			if (Status s = stage.step(views, { &start, size_t(subject ? 1 : 0) }, out); !s) {
				*error = "frame " + std::to_string(row.frame) + ": " + s.message();
				return false;
			}
			if (!subject || out.state == evidence::EvidenceState::Learning ||
			    out.state == evidence::EvidenceState::NoData)
				continue;
			if (haveMasks) {
				const uint8_t *use[evidence::kMaxCameras] = {};
				for (int c = 0; c < nc; ++c) {
					cv::Mat &tm = truthMasks[size_t(c)];
					tm = cv::imread(rec.maskPath(c, row.frame), cv::IMREAD_GRAYSCALE);
					if (tm.empty() || views[size_t(c)].data == nullptr)
						continue;
					if (!tm.isContinuous())
						tm = tm.clone();
					use[c] = tm.data;
					const uint8_t *sm = stage.mask(c);
					const size_t np = size_t(tm.cols) * size_t(tm.rows);
					for (size_t i = 0; i < np; ++i) {
						const bool t = tm.data[i] != 0, m = sm[i] != 0;
						truthFg[size_t(c)] += t;
						missed[size_t(c)] += t && !m;
						extra[size_t(c)] += m && !t;
					}
				}
				if (Status s = truthCarver.step({ use, size_t(nc) }, views, truthVoxels);
				    !s && s.code() == -ENODATA) {
					*error = "frame " + std::to_string(row.frame) + ": " + s.message();
					return false;
				}
				evidence::FitResult tf;
				if (Status s = truthFitter.fit(truthVoxels.fit, { &start, 1 }, tf); !s) {
					*error = "frame " + std::to_string(row.frame) + ": " + s.message();
					return false;
				}
				double e = 0;
				for (int j = 0; j < nb; ++j) {
					const double d =
						double((tf.mixture.mean[size_t(j)] - want.mean[size_t(j)]).norm());
					truthBlobErr[size_t(j)] += d;
					e += d;
				}
				truthCentreErr += e / nb;
			}
			r.quality.push_back(out.fit.quality);
			r.lost += out.fit.lost ? 1 : 0;
			double e = 0;
			for (int j = 0; j < nb; ++j) {
				const double d =
					double((out.fit.mixture.mean[size_t(j)] - want.mean[size_t(j)]).norm());
				blobErr[size_t(j)] += d;
				blobBias[size_t(j)] += wantRot[size_t(shapes[size_t(j)].bone)].transpose() *
						       (out.fit.mixture.mean[size_t(j)] - want.mean[size_t(j)]);
				e += d;
			}
			centreErr += e / nb;
		}
		if (r.quality.empty()) {
			*error = recording + ": no subject frames with ground truth";
			return false;
		}
		r.centreErrorMm = centreErr / double(r.quality.size());
		for (int j = 0; j < nb; ++j) {
			r.segment.push_back(int(shapes[size_t(j)].bone));
			r.blobErrorMm.push_back(blobErr[size_t(j)] / double(r.quality.size()));
			r.blobOffsetMm.push_back(blobBias[size_t(j)] / float(r.quality.size()));
		}
		r.haveMasks = haveMasks;
		if (haveMasks) {
			const double nf = double(r.quality.size());
			r.truthMaskCentreErrorMm = truthCentreErr / nf;
			for (int j = 0; j < nb; ++j)
				r.truthMaskBlobErrorMm.push_back(truthBlobErr[size_t(j)] / nf);
			for (int c = 0; c < nc; ++c) {
				const double t = std::max(truthFg[size_t(c)], 1.0);
				r.maskMissed.push_back(missed[size_t(c)] / t);
				r.maskExtra.push_back(extra[size_t(c)] / t);
			}
		}
		result.push_back(std::move(r));
	}
	return true;
}

int benchEvidence(int argc, char **argv)
{
	std::string recording;
	std::vector<float> yaws;
	ArgReader args("pirouette bench evidence", argc, argv);
	while (args.next()) {
		std::vector<int> deg;
		if (args.is("--yaw")) {
			if (args.intList(deg, -360, 360))
				for (int d : deg)
					yaws.push_back(float(d * M_PI / 180.0));
		} else if (args.is("--help") || args.is("-h")) {
			printf("usage: pirouette bench evidence RECORDING [--yaw 0,45,90,180 (degrees)]\n");
			return 0;
		} else if (!args.positional(recording))
			args.unknown();
	}
	if (args.failed()) {
		fprintf(stderr, "%s (see `pirouette bench evidence --help`)\n", args.error().c_str());
		return 2;
	}
	if (recording.empty()) {
		fprintf(stderr, "pirouette bench evidence: RECORDING is required\n");
		return 2;
	}
	if (yaws.empty())
		yaws = { 0.f, float(M_PI / 4), float(M_PI / 2), float(M_PI) };

	std::vector<FitFromTruth> fits;
	std::string err;
	if (!fitFromTruth(recording, yaws, fits, &err)) {
		fprintf(stderr, "pirouette bench evidence: %s\n", err.c_str());
		return 1;
	}
	printf("| yaw offset | frames | quality min | p10 | median | max | lost (< %.2f) | blob centre error mm (mean) |\n",
	       double(evidence::FitConfig{}.lostQuality));
	printf("|---:|---:|---:|---:|---:|---:|---:|---:|\n");
	for (const FitFromTruth &f : fits) {
		std::vector<float> q = f.quality;
		std::sort(q.begin(), q.end());
		printf("| %.0f° | %zu | %.3f | %.3f | %.3f | %.3f | %d | %.1f |\n", double(f.yawRad) * 180.0 / M_PI,
		       q.size(), double(q.front()), double(q[q.size() / 10]), double(q[q.size() / 2]), double(q.back()),
		       f.lost, f.centreErrorMm);
	}
	// Per body part (blob i is on segment shapes[i].bone): which parts the
	// evidence misplaces, e.g. the wrists' forearm and hand blobs, and the
	// systematic part of it: the mean offset in the bone's frame (x left, y
	// up, z forward in the T-pose), e.g. a blob shape that does not match the
	// rendered part's volume.
	printf("\n| blob (segment) |");
	for (const float yaw : yaws)
		printf(" centre error mm at %.0f° | mean offset in bone frame x, y, z mm (norm) |",
		       double(yaw) * 180.0 / M_PI);
	printf("\n|---|");
	for (size_t y = 0; y < yaws.size(); ++y)
		printf("---:|---:|");
	printf("\n");
	for (size_t j = 0; j < fits.front().segment.size(); ++j) {
		printf("| %s |", body::kSegments[size_t(fits.front().segment[j])].name);
		for (const FitFromTruth &f : fits) {
			const Eigen::Vector3f &b = f.blobOffsetMm[j];
			printf(" %.1f | %+.0f, %+.0f, %+.0f (%.0f) |", f.blobErrorMm[j], double(b.x()), double(b.y()),
			       double(b.z()), double(b.norm()));
		}
		printf("\n");
	}
	if (fits.front().haveMasks) {
		// Where the floor comes from: the silhouettes (stage masks vs the
		// renderer's), and the hull + fit alone (the fit on voxels carved
		// from the true masks).
		printf("\n| yaw offset | silhouette missed / extra per camera (share of true foreground) | centre error mm, stage masks | true masks |\n");
		printf("|---:|---|---:|---:|\n");
		for (const FitFromTruth &f : fits) {
			printf("| %.0f° |", double(f.yawRad) * 180.0 / M_PI);
			for (size_t c = 0; c < f.maskMissed.size(); ++c)
				printf(" %.3f / %.3f", f.maskMissed[c], f.maskExtra[c]);
			printf(" | %.1f | %.1f |\n", f.centreErrorMm, f.truthMaskCentreErrorMm);
		}
		printf("\n| blob (segment) | centre error mm at %.0f°, stage masks | true masks |\n|---|---:|---:|\n",
		       double(fits.front().yawRad) * 180.0 / M_PI);
		for (size_t j = 0; j < fits.front().segment.size(); ++j)
			printf("| %s | %.1f | %.1f |\n", body::kSegments[size_t(fits.front().segment[j])].name,
			       fits.front().blobErrorMm[j], fits.front().truthMaskBlobErrorMm[j]);
	}
	return 0;
}

} // namespace pirouette::cli
