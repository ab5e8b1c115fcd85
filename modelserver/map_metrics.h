#pragma once
// How well predicted obstacle maps match the true ones, per open-loop step: the mean squared
// error (which rewards predicting nothing on sparse maps), precision, recall and IoU of the
// occupied cells at 0.5, and the error on the cells the kinematic copy gets wrong (those where
// something moved: what a learned model exists to predict).

#include <torch/torch.h>

#include <vector>

namespace socnav::modelserver {

// One step's figures; a ratio with nothing to count (no predicted, true or moving cell) is NaN.
struct MapMetrics {
  double mse = 0.0;
  double precision = 0.0;        // of the cells predicted occupied (>= 0.5), those that are
  double recall = 0.0;           // of the occupied cells, those predicted occupied
  double iou = 0.0;              // occupied in both over occupied in either
  double moving_mse = 0.0;       // mean squared error on the cells where copy != truth
  double moving_fraction = 0.0;  // of all cells, those where copy != truth
};

// The figures of each step k of predictions [B, K, rows, cols] (occupancy probabilities or 0/1)
// against true maps and kinematic copies (0/1) of that shape. Throws std::invalid_argument when
// the shapes differ or are not 4-D.
std::vector<MapMetrics> StepwiseMapMetrics(const torch::Tensor& predicted,
                                           const torch::Tensor& truth, const torch::Tensor& copy);

}  // namespace socnav::modelserver
