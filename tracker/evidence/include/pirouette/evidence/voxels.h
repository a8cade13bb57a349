// SPDX-License-Identifier: Apache-2.0
#pragma once

// Hierarchical voxel reconstruction after Caillette & Howard 2004 (paper ref
// [4]): an octree over the rig's capture volume. Each cell's footprint in a
// camera (bounding rectangle of its 8 projected corners) is tested against the
// camera's silhouette with an integral image, O(1) per camera; cells seen empty
// are dropped, cells seen full are kept whole, mixed cells are subdivided down
// to the finest level. Surface (finest) voxels are coloured from the cameras
// that see them (a coarse z-buffer decides visibility).
//
// Lens distortion: masks are remapped once per frame into an undistorted
// pinhole image with the same K (a precomputed nearest-pixel map), so corner
// projection is a 3x4 matrix product; colours are read back through the map.
//
// Consistency rule (tolerates failed cameras and silhouette errors): a cell is
// carved when more than `maxEmptyVotes` of the cameras that see it find it
// empty, or when fewer than `minViews` usable cameras see it.

#include <cstdint>
#include <span>
#include <vector>

#include "pirouette/common/rig.h"
#include "pirouette/common/status.h"
#include "pirouette/evidence/silhouette.h"

namespace pirouette::evidence {

inline constexpr int kMaxVoxels = 1 << 18;
inline constexpr int kMaxLevels = 8;

struct VoxelConfig {
	float finestMm = 20.f;   // edge of the finest cell
	int levels = 5;          // root cell edge = finestMm * 2^(levels-1)
	int maxEmptyVotes = 0;   // k: carve when more than k seeing cameras say empty
	int minViews = 2;        // carve when fewer usable cameras see the cell
	float finestFill = 0.4f; // finest level: a camera says occupied when this share of the footprint is foreground
	int maxVoxels = 60000;   // output capacity (<= kMaxVoxels)
	int fitLevel = 1;        // fit points aggregate cells of finestMm * 2^fitLevel
	int zShift = 1;          // colour visibility z-buffer at resolution >> zShift
	float depthTolMm = 45.f; // a voxel is visible when within this of the z-buffer front
};

enum VoxelFlags : uint8_t {
	kVoxelSurface = 1u << 0,  // finest-level cell (on the hull boundary)
	kVoxelColoured = 1u << 1, // at least one camera saw it
};

// One occupied cell. ix, iy, iz index the finest grid from the volume minimum;
// the cell spans [i, i + size) finest cells on each axis.
struct Voxel {
	int16_t ix = 0, iy = 0, iz = 0;
	uint8_t size = 1; // edge in finest cells (power of 2)
	uint8_t flags = 0;
	uint8_t rgb[3] = {};
	uint8_t views = 0; // cameras the colour came from
};

// The points the blob fit runs on: occupied volume summarised per fit cell
// (centroid, weight = volume in finest cells, isotropic internal variance in
// mm²) plus colour when any voxel of the cell was coloured. Plain arrays
// (structure of arrays) so the E-step vectorises.
struct FitPoints {
	int count = 0;
	int capacity = 0;
	std::vector<float> x, y, z;   // mm, world
	std::vector<float> weight;    // finest-cell volume units
	std::vector<float> var;       // mm², internal spread per axis
	std::vector<float> r, g, b;   // RGB in [0, 1]
	std::vector<float> hasColour; // 1 or 0

	void init(int cap);
};

// Output of one reconstruction. Capacities fixed by init().
struct VoxelSet {
	int count = 0;
	int overflow = 0; // occupied cells that did not fit
	int camerasUsed = 0;
	uint64_t occupiedFinest = 0; // volume in finest cells
	std::vector<Voxel> voxels;
	FitPoints fit;
	float originMm[3] = {}; // world position of finest index (0, 0, 0)
	float finestMm = 0.f;

	void init(int maxVoxels, int maxFitPoints);
	// World centre of a voxel (mm).
	void centre(const Voxel &v, float &x, float &y, float &z) const
	{
		const float h = 0.5f * float(v.size);
		x = originMm[0] + finestMm * (float(v.ix) + h);
		y = originMm[1] + finestMm * (float(v.iy) + h);
		z = originMm[2] + finestMm * (float(v.iz) + h);
	}
};

struct VoxelStats {
	uint32_t cellsTested = 0;
	uint32_t cameraTests = 0;
	uint32_t fullCells = 0;
	uint32_t surfaceVoxels = 0;
};

class VoxelCarver
{
public:
	// Allocates per-camera maps, integral images and z-buffers. Fails when
	// the rig has more than kMaxCameras cameras, images above kMaxImagePixels,
	// more than kMaxLevels levels, or a grid too large for int16 indices.
	Status init(const common::Rig &rig, const VoxelConfig &config);
	// Sizes an output set for this carver.
	void initOutput(VoxelSet &out) const;

	// masks[c]: camera c's foreground mask (1 = foreground) at its image
	// resolution, or nullptr when the camera is missing or failed.
	// images[c]: the same camera's RGB frame (for voxel colours; may be empty).
	Status step(std::span<const uint8_t *const> masks, std::span<const ImageView> images, VoxelSet &out);

	const VoxelStats &stats() const { return stats_; }
	int cameraCount() const { return cameraCount_; }
	const VoxelConfig &config() const { return config_; }
	float rootMm() const { return rootMm_; }

	// The integral image of camera c's undistorted mask ((w+1)*(h+1)), for tests.
	const int32_t *integral(int c) const { return cams_[c].integral.data(); }

private:
	struct Cam {
		int width = 0, height = 0;
		bool identityMap = true;
		bool usable = false;
		std::vector<int32_t> map;      // undistorted pixel -> source pixel, -1 outside
		std::vector<int32_t> integral; // (w+1)*(h+1)
		std::vector<float> zbuf;
		// Per output voxel: undistorted pixel index of its centre (-1: not
		// seen) and its depth, from the z-buffer pass for the colour pass.
		std::vector<int32_t> voxelPixel;
		std::vector<float> voxelDepth;
		int zw = 0, zh = 0;
		// Homogeneous projection of finest-grid index (i, j, k):
		// h = base + i*dx + j*dy + k*dz (pixels*depth, depth mm).
		float base[3] = {}, dx[3] = {}, dy[3] = {}, dz[3] = {};
		// Per level (cell edge 2^level finest cells): the homogeneous
		// offsets of the 4 corners of the cell's near face (x, y, z) and of
		// its far face (x, y, z) from corner (i, j, k).
		float corner[kMaxLevels][6][4] = {};
	};

	void buildIntegral(Cam &cam, const uint8_t *mask);
	void visit(int i, int j, int k, int size, VoxelSet &out);
	void emit(int i, int j, int k, int size, uint8_t flags, VoxelSet &out);
	void colour(std::span<const ImageView> images, VoxelSet &out);
	void buildFitPoints(VoxelSet &out);

	VoxelConfig config_;
	int cameraCount_ = 0;
	Cam cams_[kMaxCameras];
	int usable_[kMaxCameras] = {};
	int usableCount_ = 0;
	int lastCarver_ = 0; // index into usable_ of the camera that carved last
	int rootSize_ = 1;   // in finest cells
	int roots_[3] = {};
	float rootMm_ = 0.f;
	float originMm_[3] = {};
	VoxelStats stats_;
};

} // namespace pirouette::evidence
