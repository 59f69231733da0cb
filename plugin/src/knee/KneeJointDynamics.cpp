#include "vo2sim/KneeJointDynamics.h"

namespace vo2sim {

using SimTK::Mat33;
using SimTK::Vec3;

namespace {
// The axial vector of the skew-symmetric part of A.
Vec3 veeOfSkew(const Mat33& A) {
    return 0.5 * Vec3(A[2][1] - A[1][2], A[0][2] - A[2][0], A[1][0] - A[0][1]);
}
}  // namespace

KneeJointDynamics::KneeJointDynamics(const KneeExtensionSystem& system) : m_kinematics(system.getKinematics()) {
    SimTK::Inertia I;
    m_kinematics.calcShankMassProperties(m_mass, m_massCenter, I);
    m_inertia = I.toMat33();
    // Gravity points along the ground's -y; the base frame is rotated in the ground.
    const double g = m_kinematics.getModel().getGravity();
    m_gravity = ~m_kinematics.getBaseInGround().R() * Vec3(0, -g, 0);
    const KneeExtensionErgometer& erg = system.getErgometer();
    m_ankle = erg.getAnkleStation();
    m_direction = Vec3(erg.getDirection());
    m_constant = erg.getConstant();
}

KneeJointDynamics::Terms KneeJointDynamics::calcTerms(double q) const {
    LegKinematics::Pose X;
    Mat33 ddR;
    Vec3 ddp;
    m_kinematics.calcShankPoseAndCurvature(q, X, ddR, ddp);
    const Mat33 R = X.R.asMat33();
    const Vec3 c = X.p + R * m_massCenter;
    const Vec3 dc = X.dp + X.dR * m_massCenter;
    const Vec3 ddc = ddp + ddR * m_massCenter;
    const Vec3 w = veeOfSkew(~R * X.dR);
    const Vec3 dw = veeOfSkew(~R * ddR);
    Terms t;
    t.mass = m_mass * (~dc * dc) + ~w * (m_inertia * w);
    t.massDerivative = 2.0 * m_mass * (~dc * ddc) + 2.0 * (~w * (m_inertia * dw));
    t.gravityForce = m_mass * (~m_gravity * dc);
    t.potentialEnergy = -m_mass * (~m_gravity * c);
    const Vec3 dAnkle = X.dp + X.dR * m_ankle;
    t.ergometerArm = ~(R * m_direction) * dAnkle;
    t.ergometerArmDerivative = ~(X.dR * m_direction) * dAnkle + ~(R * m_direction) * (ddp + ddR * m_ankle);
    return t;
}

}  // namespace vo2sim
