#pragma once
/** @file
 * The study's optimization variables: one periodic rectangular excitation pulse per free muscle
 * (Tsianos & MacFadden 2016, PLoS Comput Biol 12:e1004911, Methods). */
#include <string>
#include <vector>

namespace vo2sim {

/** Where each pulse parameter of a parameter vector lives, and the range it may take.
 *
 * A parameter vector holds, for each free muscle in order, 3 values: the amplitude A in [0, 1]
 * (the excitation during the pulse), the onset phase in (-T/2, T/2] (s; the pulse's start
 * relative to each period's, Excitation::pulse) and the duration in [0, T] (s), T the task's
 * period. The knee task has two layouts (KneeExtensionTask::getPulseLayout): all model muscles
 * (3 x 13 = 39 values, the study's search) and the quadriceps VL, VI, VM, RF alone (12 values,
 * every other muscle unexcited: the study's check on the global optimum).
 *
 * The optimizers search a closed box: getSearchLowerBounds() is getLowerBounds() with the
 * phase's excluded end -T/2 moved in by PhaseMargin x T, so that every point of the box is a
 * valid set. */
class PulseParameterLayout {
public:
    static constexpr int ParametersPerMuscle = 3;  ///< amplitude, phase_s, duration_s
    /// The positions of a muscle's three values, from 3 x (its position among the free muscles).
    enum Parameter { Amplitude = 0, Phase = 1, Duration = 2 };
    /// The search box's distance from the phase's excluded lower end, as a fraction of T.
    static constexpr double PhaseMargin = 1e-9;

    /// `muscleCodes`: the free muscles, in parameter order; `muscleIndices`: their positions
    /// among the model's `numModelMuscles` muscles; `period_s`: T.
    PulseParameterLayout(std::vector<std::string> muscleCodes, std::vector<int> muscleIndices, int numModelMuscles,
                         double period_s);

    const std::vector<std::string>& getMuscleCodes() const { return m_codes; }
    const std::vector<int>& getMuscleIndices() const { return m_indices; }
    int getNumMuscles() const { return int(m_codes.size()); }
    int getNumModelMuscles() const { return m_numModelMuscles; }
    int getNumParameters() const { return ParametersPerMuscle * getNumMuscles(); }
    double getPeriod() const { return m_period; }  ///< T (s)
    /// "VL amplitude", "VL phase_s", "VL duration_s", ... in parameter order.
    std::vector<std::string> getParameterNames() const;

    /// The valid ranges' ends: amplitude [0, 1], phase (-T/2, T/2] s (its lower end excluded),
    /// duration [0, T] s.
    std::vector<double> getLowerBounds() const;
    std::vector<double> getUpperBounds() const;
    /// The closed search box's lower ends: getLowerBounds() with the phase at -T/2 + PhaseMargin T.
    std::vector<double> getSearchLowerBounds() const;

    /// Throws InvalidParameter (from `where`) naming the muscle, parameter and index of the first
    /// value out of its range, or the count if it is not getNumParameters().
    void checkParameters(const std::vector<double>& parameters, const std::string& where) const;
    /// The model's full vector (3 x getNumModelMuscles()) of a vector of this layout, the other
    /// muscles unexcited (zeros).
    std::vector<double> expand(const std::vector<double>& parameters) const;
    /// This layout's values taken from a model's full vector.
    std::vector<double> select(const std::vector<double>& fullParameters) const;

private:
    std::vector<std::string> m_codes;
    std::vector<int> m_indices;
    int m_numModelMuscles;
    double m_period;
};

}  // namespace vo2sim
