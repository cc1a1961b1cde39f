// Automatic intensity thresholds for the vessel and footprint segmentations, where the
// paper (Morin et al. 2017 §5.1.4, §5.2.1, §5.2.2, Table 4) leaves thresholds to an
// operator or to a histogram reading. Plain interface (no ITK in this header).
//
// second_peak_threshold (MRA MIPs, §5.1.4: "a threshold set just after the second peak of
// the histogram", the peaks being background and soft tissue):
//  1. histogram of the values: 256 bins of equal width on [min, max];
//  2. smoothed by a Gaussian of sigma = 2 bins (truncated at 3 sigma, edge bins repeated);
//  3. peaks: bins b whose smoothed count is > that of b - 1 and >= that of b + 1 (a
//     missing neighbour counts as lower) and that hold at least 1% of all values;
//  4. the second peak is the second such peak in increasing intensity (the first when
//     there is only one: a crop without background);
//  5. the threshold is the centre of the first bin above that peak whose smoothed count
//     drops below 5% of the peak's, or, if lower, of bin peak + ceil(2.72 w), w the bins
//     from the peak to the first one below half its count: just past the tissue tail, so
//     that only the bright (flow- or contrast-filled) vessels remain above it. A MIP ray
//     through tissue holds the maximum of many noisy voxels, a Gumbel-shaped peak, which
//     falls to 5% of its mode at 2.72 times its upper half width (z = 3.977 against
//     1.460), so on a tissue-only tail both give the same bin (tested on noise MIPs).
//     The second one matters when vessels fill many MIP pixels: their counts then hold
//     the histogram above 5% of the tissue peak far past the tissue tail (on the colin27
//     phantom, up to about 150 in two of the three MIPs, brighter than the 0.5 mm
//     vessels), while the tissue's own half width is not touched by them.
// otsu_threshold: Otsu's between-class-variance threshold on a 256-bin histogram of the
// values on [min, max] (ITK's OtsuThresholdCalculator); values >= it are the bright class.
#pragma once

#include <string>
#include <vector>

namespace brainshift {

struct HistogramThreshold {
  float threshold = 0;   // same unit as the values
  float peak = 0;        // second_peak_threshold: the centre of the peak used; otsu: 0
  int peaks_found = 0;   // second_peak_threshold: significant peaks (step 3); otsu: 0
};

// Throws std::invalid_argument naming `what` when values is empty, holds a non-finite
// value or is constant (no contrast to threshold).
HistogramThreshold second_peak_threshold(const std::vector<float>& values, const std::string& what);
float otsu_threshold(const std::vector<float>& values, const std::string& what);

}  // namespace brainshift
