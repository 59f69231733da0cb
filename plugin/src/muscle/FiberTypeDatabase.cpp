#include "vo2sim/FiberTypeDatabase.h"

#include "io/EmbeddedData.h"
#include "io/JsonDocument.h"
#include "vo2sim/DataFileError.h"
#include "vo2sim/InvalidParameter.h"

#include <cmath>

namespace vo2sim {

namespace {

using detail::JsonView;

MuscleTissue readTissue(const JsonView& t) {
    MuscleTissue m;
    m.specificTension_Pa = t.getSourcedNumber("specific_tension_N_per_cm2") * 1e4;
    m.density_kg_per_m3 = t.getSourcedNumber("density_g_per_cm3") * 1e3;
    m.optimalSarcomereLength_m = t.getSourcedNumber("optimal_sarcomere_length_um") * 1e-6;
    m.eta = t.getSourcedNumber("viscosity_eta_F0_s_per_L0");
    m.c1 = t.getSourcedNumber("PE1_c1");
    m.k1 = t.getSourcedNumber("PE1_k1");
    m.Lr1 = t.getSourcedNumber("PE1_Lr1");
    m.c2 = t.getSourcedNumber("PE2_c2");
    m.k2 = t.getSourcedNumber("PE2_k2");
    m.Lr2 = t.getSourcedNumber("PE2_Lr2");
    m.cT = t.getSourcedNumber("SE_cT");
    m.kT = t.getSourcedNumber("SE_kT");
    m.LrT = t.getSourcedNumber("SE_LrT");
    return m;
}

FiberType readFiberType(const JsonView& f, const std::string& name) {
    FiberType t;
    t.name = name;
    const double rank = f.getSourcedNumber("recruitment_rank");
    if (rank != std::floor(rank)) f.get("recruitment_rank").fail("must be an integer");
    t.recruitmentRank = int(rank);
    t.f05_pps = f.getSourcedNumber("f05_pps");
    t.fmin = f.getSourcedNumber("fmin_f05");
    t.fmax = f.getSourcedNumber("fmax_f05");
    t.FL_omega = f.getSourcedNumber("FL_omega");
    t.FL_beta = f.getSourcedNumber("FL_beta");
    t.FL_rho = f.getSourcedNumber("FL_rho");
    t.Vmax = f.getSourcedNumber("Vmax_L0_per_s");
    t.cV0 = f.getSourcedNumber("cV0");
    t.cV1 = f.getSourcedNumber("cV1");
    t.aV0 = f.getSourcedNumber("aV0");
    t.aV1 = f.getSourcedNumber("aV1");
    t.aV2 = f.getSourcedNumber("aV2");
    t.bV = f.getSourcedNumber("bV_L0_per_s");
    t.V05 = f.getSourcedNumber("V05_L0_per_s");
    t.af = f.getSourcedNumber("af");
    t.nf0 = f.getSourcedNumber("nf0");
    t.nf1 = f.getSourcedNumber("nf1");
    t.Tf1 = f.getSourcedNumber("Tf1_ms") * 1e-3;
    t.Tf2 = f.getSourcedNumber("Tf2_ms") * 1e-3;
    t.Tf3 = f.getSourcedNumber("Tf3_ms") * 1e-3;
    t.Tf4 = f.getSourcedNumber("Tf4_ms") * 1e-3;
    t.aS1 = f.getSourcedNumber("aS1");
    t.aS2 = f.getSourcedNumber("aS2");
    t.TS = f.getSourcedNumber("TS_ms") * 1e-3;
    t.sagThreshold = f.getSourcedNumber("sag_threshold_f05");
    t.cY = f.getSourcedNumber("cY");
    t.VY = f.getSourcedNumber("VY_L0_per_s");
    t.TY = f.getSourcedNumber("TY_ms") * 1e-3;
    return t;
}

}  // namespace

FiberTypeDatabase FiberTypeDatabase::parse(const std::string& jsonText, const std::string& origin) {
    const JsonView root = detail::parseJson(jsonText, origin);
    detail::checkFormat(root, "vo2sim.fiber_types", 1);
    FiberTypeDatabase db;
    db.m_name = root.get("name").asString();
    db.m_tissue = readTissue(root.get("tissue"));
    const JsonView types = root.get("fiber_types");
    for (const auto& key : types.getKeys())
        if (key != "slow" && key != "fast")
            types.get(key).fail("unknown fiber type \"" + key + "\" (expected \"slow\" and \"fast\")");
    db.m_slow = readFiberType(types.get("slow"), "slow");
    db.m_fast = readFiberType(types.get("fast"), "fast");
    try {
        db.validate();
    } catch (const InvalidParameter& e) {
        throw DataFileError(origin, "", 0, e.what());
    }
    return db;
}

FiberTypeDatabase FiberTypeDatabase::load(const std::string& path) {
    return parse(detail::readTextFile(path), path);
}

const FiberTypeDatabase& FiberTypeDatabase::getHumanVM401() {
    static const FiberTypeDatabase db = parse(
        detail::getEmbeddedDataFile("fiber_types/human_vm401.json"),
        detail::embeddedOrigin("fiber_types/human_vm401.json"));
    return db;
}

void FiberTypeDatabase::validate() const {
    const std::string where = "fiber-type database '" + m_name + "'";
    m_tissue.validate(where);
    m_slow.validate(where);
    m_fast.validate(where);
    if (!(m_slow.recruitmentRank < m_fast.recruitmentRank))
        throw InvalidParameter(where, "fast recruitment_rank", double(m_fast.recruitmentRank),
                               "slow fibers must be recruited before fast ones (lower rank)");
}

}  // namespace vo2sim
