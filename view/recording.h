// cablepath view: one cable of a scenario (its guides, configurations and sub-segment counts)
// simulated over one motion, with the poses and per-sub-segment quantities kept at the samples a
// viewer plays (a fixed rate plus the exact steps of the three conditions' extremes).
#pragma once

#include <string>
#include <vector>

#include "optimize/scenario.h"

namespace cablepath {

// Which cable to show: the guides it runs through (scenario guide indices, in cable order), the
// candidate configuration of each, and the sub-segment count of each segment between them.
struct CableChoice {
  std::string label;              // how the file and page name it: "d*", "closest candidate", "C3:123"
  std::string detail;             // one line on how it was chosen
  std::vector<int> guides;        // scenario guide indices, consecutive
  std::vector<int> configs;       // candidate index per entry of `guides`; -1: the simulate section's pose
  std::vector<int> sub_segments;  // per segment, guides.size() - 1 entries
  std::vector<int> segments;      // scenario segment index per segment
  // Throws std::invalid_argument naming the scenario, guide or segment that does not fit.
  void Validate(const Scenario& sc) const;
};

// The per-sub-segment state of the cable at one motion step.
struct CableSample {
  double time = 0.0;              // s from the start of the motion
  long long step = 0;             // motion step k (time = k dt)
  std::vector<Pose> X_WS;         // pose of each sub-segment in the robot's world frame (m)
  std::vector<double> curvature;  // m, per sub-segment: the smaller radius of its two joints
  std::vector<double> stretch;    // ratio, per sub-segment: the larger stretch of its two joints
  std::vector<double> impulse;    // N s, per sub-segment: normal contact impulse of that step
};

// Extremes of the three conditions per chart window (a viewer's chart of the whole motion).
struct ConditionTrace {
  double window = 0.01;               // s, width of each window
  std::vector<double> time;           // s, end of each window
  std::vector<double> max_impulse;    // N s
  std::vector<double> max_stretch;    // ratio
  std::vector<double> min_curvature;  // m
};

struct RecordOptions {
  double sample_rate = 50.0;   // Hz, animation samples (plus the extremes' steps)
  double chart_window = 0.01;  // s, ConditionTrace::window
  // Stop at the first violation as the optimizer does (false: the whole motion, to see it all).
  bool stop_at_first_violation = false;
  void Validate() const;  // throws std::invalid_argument naming the field and value
};

struct Recording {
  CableChoice choice;
  std::vector<GuideFrame> guides;  // as passed to RunCable
  RunRecord record;
  std::vector<CableSample> samples;  // increasing time: the rate's grid and the extremes' steps
  ConditionTrace trace;
  std::vector<int> segment_of;  // per sub-segment: index into choice.segments
  double dt = 0.0;              // s, the motion's step
  double sample_rate = 50.0;    // Hz, RecordOptions::sample_rate
};

// Runs RunCable for `choice` over `motion` with an observer that keeps the samples. Throws
// std::invalid_argument for a choice that does not fit the scenario (names it).
Recording RecordCable(const Scenario& sc, const Motion& motion, const CableChoice& choice,
                      const RecordOptions& options = {});

// The fixed cable of the scenario's `simulate` section. Throws std::invalid_argument when the
// scenario has none.
CableChoice SimulateChoice(const Scenario& sc);

}  // namespace cablepath
