// Wall time of the knee task on the typical set, summaries only, from C++ (no Python in the
// loop), for A/B comparisons of two vo2sim builds run alternately in one shell session:
//
//   g++ -O2 -std=c++17 -DNDEBUG -I plugin/include -I /usr/include/simbody \
//       scripts/benchmarks/time_knee_task.cpp -L BUILD/plugin -lvo2sim \
//       -lSimTKsimbody -lSimTKmath -lSimTKcommon -Wl,-rpath,BUILD/plugin -o time_knee_task
//   ./time_knee_task [repeats=5] [tolerance=default] [steps]
//
// Prints the mean wall time per simulation, the real-time factor and the integrator counts;
// with `steps`, also where the steps fall: how many come within 1, 2, 5, 10, 20 and 50 ms after
// a restart (Settings::recordSteps; docs/benchmarks.md).
#include "vo2sim/KneeExtensionTask.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
    using vo2sim::KneeExtensionTask;
    KneeExtensionTask task;
    const std::vector<double> p = task.getTypicalParameterSet();
    KneeExtensionTask::Settings s;
    s.load_W = 23.5;
    s.outputInterval_s = 0;
    const int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
    if (argc > 2 && std::strcmp(argv[2], "default") != 0) s.relativeTolerance = s.absoluteTolerance = std::atof(argv[2]);
    const bool steps = argc > 3 && std::strcmp(argv[3], "steps") == 0;
    KneeExtensionTask::Result r = task.simulate(p, s);  // warm-up
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < repeats; ++i) r = task.simulate(p, s);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats;
    const double simulated = s.numCycles * task.getPeriod();
    std::printf("wall %.4f s per simulation, real-time factor %.2f; steps %ld, rhs %ld, jacobians %ld, restarts %ld; "
                "metabolic rate %.4f W, last-cycle movement error %.4f deg^2 s\n",
                wall, simulated / wall, r.numSteps, r.numRhsEvaluations, r.numJacobianEvaluations, r.numRestarts,
                r.metabolicRate_W, r.movementError_deg2s.back());
    if (!steps) return 0;
    s.recordSteps = true;
    r = task.simulate(p, s);
    std::printf("%zu steps, %zu restarts; steps within a time after the last restart:\n", r.stepTimes_s.size(),
                r.restartTimes_s.size());
    for (double window : {1e-3, 2e-3, 5e-3, 10e-3, 20e-3, 50e-3}) {
        long n = 0;
        for (double t : r.stepTimes_s) {
            // The last restart at or before the step's start (a step ending at a restart time
            // belongs to the segment before it).
            auto it = std::lower_bound(r.restartTimes_s.begin(), r.restartTimes_s.end(), t);
            if (it == r.restartTimes_s.begin()) continue;
            n += t - *(it - 1) < window;
        }
        std::printf("  %4.0f ms: %ld (%.0f %%)\n", window * 1e3, n, 100.0 * double(n) / double(r.stepTimes_s.size()));
    }
    return 0;
}
