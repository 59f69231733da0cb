#include "vo2sim/KneeMuscleGeometry.h"

#include "actuators/StateValue.h"
#include "vo2sim/InvalidParameter.h"

namespace vo2sim {

KneeMuscleGeometry::KneeMuscleGeometry(const SimTK::GeneralForceSubsystem& forces, const LegKinematics& kinematics,
                                       const SimTK::MobilizedBody& knee)
    : m_forces(forces), m_kinematics(&kinematics), m_knee(knee),
      m_numMuscles(int(kinematics.getModel().getMuscles().size())) {}

void KneeMuscleGeometry::realizeTopology(SimTK::State& s) const {
    Paths init{std::vector<double>(m_numMuscles, 0.0), std::vector<double>(m_numMuscles, 0.0)};
    m_cache = m_forces.allocateLazyCacheEntry(s, SimTK::Stage::Position, new SimTK::Value<Paths>(init));
    m_region = m_forces.allocateDiscreteVariable(s, SimTK::Stage::Position, new SimTK::Value<int>(-1));
}

void KneeMuscleGeometry::setRegion(SimTK::State& s, int region) const {
    const int n = int(m_kinematics->getSwitchingAngles().size());
    if (region < -1 || region > n)
        throw InvalidParameter("knee muscle geometry", "region", double(region),
                               "must be -1 (follow the knee angle) or in [0, " + std::to_string(n) + "]");
    detail::updValueOf<int>(m_forces.updDiscreteVariable(s, m_region)) = region;
}

int KneeMuscleGeometry::getRegion(const SimTK::State& s) const {
    return detail::valueOf<int>(m_forces.getDiscreteVariable(s, m_region));
}

const KneeMuscleGeometry::Paths& KneeMuscleGeometry::get(const SimTK::State& s) const {
    const SimTK::SubsystemIndex sub = m_forces.getMySubsystemIndex();
    Paths& p = detail::updValueOf<Paths>(s.updCacheEntry(sub, m_cache));
    if (!s.isCacheValueRealized(sub, m_cache)) {
        const int region = getRegion(s);
        if (region < 0) m_kinematics->calcAllPathLengths(getKneeAngle(s), p.length.data(), p.derivative.data());
        else m_kinematics->calcAllPathLengthsInRegion(getKneeAngle(s), region, p.length.data(), p.derivative.data());
        s.markCacheValueRealized(sub, m_cache);
    }
    return p;
}

}  // namespace vo2sim
