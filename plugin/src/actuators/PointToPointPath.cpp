#include "vo2sim/PointToPointPath.h"

#include "vo2sim/InvalidParameter.h"

namespace vo2sim {

PointToPointPath::PointToPointPath(const SimTK::MobilizedBody& body1, const SimTK::Vec3& station1,
                                   const SimTK::MobilizedBody& body2, const SimTK::Vec3& station2)
    : m_body1(body1), m_body2(body2), m_station1(station1), m_station2(station2) {}

SimTK::Vec3 PointToPointPath::calcDirection(const SimTK::State& s, double& length) const {
    const SimTK::Vec3 r = m_body2.findStationLocationInGround(s, m_station2) -
                          m_body1.findStationLocationInGround(s, m_station1);
    length = r.norm();
    if (!(length > 0))
        throw InvalidParameter("point-to-point path", "length_m", length,
                               "the two points coincide, so the path has no direction");
    return r / length;
}

double PointToPointPath::calcLength(const SimTK::State& s) const {
    double L;
    calcDirection(s, L);
    return L;
}

void PointToPointPath::calcLengthAndSpeed(const SimTK::State& s, double& length, double& speed) const {
    const SimTK::Vec3 e = calcDirection(s, length);
    speed = ~e * (m_body2.findStationVelocityInGround(s, m_station2) -
                  m_body1.findStationVelocityInGround(s, m_station1));
}

void PointToPointPath::applyTension(const SimTK::State& s, double T, SimTK::Vector_<SimTK::SpatialVec>& bodyForces,
                                    SimTK::Vector&) const {
    double L;
    const SimTK::Vec3 e = calcDirection(s, L);
    m_body1.applyForceToBodyPoint(s, m_station1, T * e, bodyForces);
    m_body2.applyForceToBodyPoint(s, m_station2, -T * e, bodyForces);
}

}  // namespace vo2sim
