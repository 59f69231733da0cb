#include "vo2sim/KneeMusclePath.h"

#include "vo2sim/InvalidParameter.h"

namespace vo2sim {

KneeMusclePath::KneeMusclePath(const KneeMuscleGeometry& geometry, int muscle)
    : m_geometry(&geometry), m_muscle(muscle) {
    const int n = geometry.getNumMuscles();
    if (muscle < 0 || muscle >= n)
        throw InvalidParameter("knee muscle path", "muscle index", double(muscle),
                               "must be in [0, " + std::to_string(n) + ")");
}

double KneeMusclePath::calcLength(const SimTK::State& s) const { return m_geometry->getLengths(s)[m_muscle]; }

void KneeMusclePath::calcLengthAndSpeed(const SimTK::State& s, double& length, double& speed) const {
    length = m_geometry->getLengths(s)[m_muscle];
    speed = m_geometry->getLengthDerivatives(s)[m_muscle] * m_geometry->getKneeSpeed(s);
}

void KneeMusclePath::applyTension(const SimTK::State& s, double T, SimTK::Vector_<SimTK::SpatialVec>&,
                                  SimTK::Vector& mobilityForces) const {
    m_geometry->getKnee().applyOneMobilityForce(s, SimTK::MobilizerUIndex(0),
                                                -T * m_geometry->getLengthDerivatives(s)[m_muscle], mobilityForces);
}

double KneeMusclePath::calcMomentArm(const SimTK::State& s) const {
    return -m_geometry->getLengthDerivatives(s)[m_muscle];
}

}  // namespace vo2sim
