// SPDX-License-Identifier: Apache-2.0
#pragma once

// Safe model updates on the A/B slots. `pirouette model install` writes the
// inactive slot and puts it on trial: a marker file beside it,
// `<slot>.trial`, holding "installed". The firmware, starting on a slot
// whose marker says "installed", rewrites it to "started" and runs; once
// tracker.trial_frames frame sets were processed without a processing error
// the marker is removed (confirmed). A start that finds "started" knows the
// previous trial run never confirmed (it crashed, hung and was killed by the
// watchdog, or the tracker refused the image): the slot is rejected -- the
// image is renamed to `<slot>.rejected`, so neither the slot choice nor the
// next install sees it -- and the box runs on the other slot. A clean stop
// before the confirmation puts the marker back to "installed" (the image did
// not fail). Everything here runs at start and on the run's 1 Hz thread,
// never on the frame path.

#include <cstdint>
#include <cstdio>
#include <string>

#include "pirouette/image/slots.h"

namespace pirouette::firmware {

enum class TrialMark : uint8_t { None, Installed, Started };

inline std::string trialMarkPath(const std::string &slot) { return slot + ".trial"; }
inline std::string rejectedPath(const std::string &slot) { return slot + ".rejected"; }

inline TrialMark readTrialMark(const std::string &slot)
{
	FILE *f = std::fopen(trialMarkPath(slot).c_str(), "r");
	if (!f)
		return TrialMark::None;
	char line[32] = {};
	const bool got = std::fgets(line, sizeof(line), f) != nullptr;
	std::fclose(f);
	if (!got)
		return TrialMark::Started; // unreadable: treat as a start that never confirmed
	return std::string(line).rfind("installed", 0) == 0 ? TrialMark::Installed : TrialMark::Started;
}

// Atomic (temp + rename); false + error naming the file.
inline bool writeTrialMark(const std::string &slot, TrialMark m, std::string *error)
{
	const char *text = m == TrialMark::Installed ? "installed\n" : "started\n";
	image::Diagnostic why;
	const std::string path = trialMarkPath(slot);
	if (!image::writeFileAtomic(path.c_str(),
				    { reinterpret_cast<const uint8_t *>(text), std::char_traits<char>::length(text) },
				    image::systemFileIo(), &why)) {
		if (error)
			*error = path + ": " + why.message();
		return false;
	}
	return true;
}

inline void clearTrialMark(const std::string &slot) { (void)std::remove(trialMarkPath(slot).c_str()); }

// The run's view of the trial of its slot.
class ModelTrial
{
public:
	enum class State : uint8_t { None, Trial, Confirmed };
	// Starting on `slot` whose marker said "installed": marks it "started".
	bool begin(const std::string &slot, uint64_t confirmFrames, std::string *error);
	// Run thread, 1 Hz or more often: confirms once goodFrames >= N.
	void tick(uint64_t goodFrames);
	// The run ends cleanly: an unconfirmed trial goes back to "installed".
	void end();
	State state() const { return state_; }

private:
	std::string slot_;
	uint64_t confirmFrames_ = 0;
	State state_ = State::None;
};

// Moves a slot's image aside (`<slot>.rejected`) and removes its marker;
// false + error when the rename fails (the slot then stays as it is).
bool rejectSlot(const std::string &slot, std::string *error);

} // namespace pirouette::firmware
