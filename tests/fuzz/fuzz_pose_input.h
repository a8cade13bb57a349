// SPDX-License-Identifier: Apache-2.0
#pragma once

// Shared by the encoder fuzz targets: a hal::PoseMessage read field by field
// from the fuzzer's bytes (raw float bit patterns, so NaN, +-inf, huge and
// subnormal values come for free), independent of struct padding. Missing
// bytes read as zero. The seed generator (corpus/make_pose_seeds.py) writes
// the same layout.

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "pirouette/hal/pose_sink.h"

namespace pirouette::fuzz {

class ByteReader
{
public:
	ByteReader(const uint8_t *data, size_t size) : data_(data), size_(size) {}
	template<typename T>
	T take()
	{
		T v{};
		uint8_t b[sizeof(T)] = {};
		for (size_t i = 0; i < sizeof(T); ++i)
			b[i] = at_ < size_ ? data_[at_++] : 0;
		std::memcpy(&v, b, sizeof(T));
		return v;
	}
	const uint8_t *rest() const { return data_ + (at_ < size_ ? at_ : size_); }
	size_t restSize() const { return at_ < size_ ? size_ - at_ : 0; }

private:
	const uint8_t *data_;
	size_t size_;
	size_t at_ = 0;
};

inline hal::PoseMessage readPose(ByteReader &r)
{
	hal::PoseMessage p;
	p.frameSeq = r.take<uint64_t>();
	p.triggerNs = r.take<int64_t>();
	p.exposureMidNs = r.take<int64_t>();
	p.publishNs = r.take<int64_t>();
	p.status = r.take<uint32_t>();
	p.confidence = r.take<float>();
	for (float &v : p.rootPositionMm)
		v = r.take<float>();
	for (float &v : p.rootQuat)
		v = r.take<float>();
	for (float &v : p.jointAnglesRad)
		v = r.take<float>();
	for (auto &j : p.jointsMm)
		for (float &v : j)
			v = r.take<float>();
	p.camerasUsed = r.take<uint8_t>();
	p.camerasTotal = r.take<uint8_t>();
	for (auto &q : p.boneQuat)
		for (float &v : q)
			v = r.take<float>();
	for (auto &o : p.boneOffsetMm)
		for (float &v : o)
			v = r.take<float>();
	p.bonesValid = r.take<uint8_t>();
	return p;
}

} // namespace pirouette::fuzz
