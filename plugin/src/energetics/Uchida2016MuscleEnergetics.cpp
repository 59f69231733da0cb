#include "vo2sim/Uchida2016MuscleEnergetics.h"

namespace vo2sim {

Uchida2016MuscleEnergetics::Options Uchida2016MuscleEnergetics::getDefaultOptions() {
    Options o;
    o.useBhargavaRecruitment = true;
    o.includeNegativeMechanicalWork = true;
    o.forbidNegativeTotalPower = true;
    return o;
}

Uchida2016MuscleEnergetics::Uchida2016MuscleEnergetics(const MuscleEnergeticsProperties& muscle)
    : Uchida2016MuscleEnergetics(muscle, getDefaultOptions()) {}

Uchida2016MuscleEnergetics::Uchida2016MuscleEnergetics(const MuscleEnergeticsProperties& muscle,
                                                       const Options& options)
    : m_model(muscle, options) {}

}  // namespace vo2sim
