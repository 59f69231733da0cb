// The JSON reader behind every data file under hostile input: deep nesting, many and duplicate
// keys, byte-order marks, bytes that are not UTF-8, huge numbers and files; each refused (or
// read) quickly with a DataFileError naming the file and line, never a crash. Exercised through
// the public loaders (KneeModel::parse), which every data file goes through the same way.
#include <gtest/gtest.h>

#include <vo2sim/DataFileError.h>
#include <vo2sim/KneeModel.h>

#include "test_util.h"

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <string>

using namespace vo2sim;

namespace {
const std::string kFile = std::string(VO2SIM_MODELS_DIR) + "/knee/tsianos2016_knee.json";

// The DataFileError `json` gives, and how long it took (s).
// This thread's CPU time (s): unlike the wall clock, it does not count the time the thread waits
// for a core on a shared machine.
double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

std::string errorOf(const std::string& json, double* seconds = nullptr) {
    const double t0 = threadCpuSeconds();
    std::string what;
    try {
        KneeModel::parse(json, "hostile.json");
        what = "(accepted)";
    } catch (const DataFileError& e) {
        EXPECT_EQ(e.getFile(), "hostile.json");
        what = e.what();
    }
    if (seconds) *seconds = threadCpuSeconds() - t0;
    return what;
}

void expectContains(const std::string& what, const std::string& fragment) {
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
}
}  // namespace

TEST(JsonReader, DeepNestingIsRefusedAtTheDepthLimitNotByTheStack) {
    // 50,000 levels crashed the recursive reader (segmentation fault) before the limit.
    for (const char* open : {"[", "{\"a\":"}) {
        std::string deep;
        for (int i = 0; i < 50000; ++i) deep += open;
        const std::string what = errorOf(deep);
        expectContains(what, "nested deeper than the 64 levels");
        expectContains(what, "hostile.json:1:");
    }
    // 64 levels are read (and then refused as a model, for lacking its keys).
    std::string ok = std::string(63, '[') + std::string(63, ']');
    expectContains(errorOf("{\"x\": " + ok + "}"), "missing key \"format\"");
}

TEST(JsonReader, ManyKeysAreReadAndADuplicateFoundInLinearTime) {
    // The pairwise duplicate check took 41 s for 200,000 keys. Not a time limit (the machines are
    // shared): the growth, measured in this process as thread CPU time (the wall clock measured
    // 168x once, with two optimizer threads on the two cores), the fastest of three runs of each,
    // interleaved. Sixteen times the keys cost about 50 times the time here (the larger
    // file's tables outgrow the caches), a pairwise check 256 times or more: the limit is
    // between.
    auto keys = [](int n, const std::string& last) {
        std::string text = "{";
        for (int i = 0; i < n; ++i) text += "\"k" + std::to_string(i) + "\": 0,\n";
        return text + last + "}";
    };
    const std::string small = keys(25000, "\"k17\": 1"), large = keys(400000, "\"k17\": 1");
    double fastest[2] = {1e300, 1e300};
    for (int repeat = 0; repeat < 3; ++repeat) {
        double s = 0;
        expectContains(errorOf(small, &s), "hostile.json:25001: malformed JSON: duplicate key \"k17\"");
        fastest[0] = std::min(fastest[0], s);
        expectContains(errorOf(large, &s), "hostile.json:400001: malformed JSON: duplicate key \"k17\"");
        fastest[1] = std::min(fastest[1], s);
    }
    EXPECT_LT(fastest[1] / fastest[0], 128.0) << "25,000 keys " << fastest[0] << " s, 400,000 keys " << fastest[1] << " s";
    // Without the duplicate, every key is read and the file refused for what it lacks.
    expectContains(errorOf(keys(200000, "\"last\": 1")), "missing key \"format\"");
}

TEST(JsonReader, ALeadingByteOrderMarkIsReadAnyOtherRefused) {
    const std::string model = vo2sim_test::readFile(kFile);
    EXPECT_EQ(KneeModel::parse("\xEF\xBB\xBF" + model, "bom.json").getMuscles().size(), 13u);
    expectContains(errorOf("{\n\"a\": \"x\xEF\xBB\xBFy\"}"), "hostile.json:2: malformed JSON: a byte-order mark inside");
}

TEST(JsonReader, BytesThatAreNotUtf8AreRefusedWithTheirLineAndNeverShownRaw) {
    for (const std::string bad : {std::string("\xC0\xAF"), std::string("\xED\xA0\x80"), std::string("\xFF"),
                                  std::string("\xE2\x82")}) {
        const std::string what = errorOf("{\n\n\"a\": \"" + bad + "\"}");
        expectContains(what, "hostile.json:3: malformed JSON: not UTF-8 (byte 0x");
        EXPECT_EQ(what.find(bad), std::string::npos);
    }
    expectContains(errorOf("{\"a\": \"\\ud800\"}"), "lone high surrogate");
    expectContains(errorOf("{\"a\": \"\\udc00\"}"), "lone low surrogate");
    expectContains(errorOf("{\"a\": \"tab\there\"}"), "control character (byte 0x09) inside a string");
    expectContains(errorOf("\x01"), "unexpected byte 0x01");
}

TEST(JsonReader, NumbersOutOfRangeAreRefusedNotReadAsInfinity) {
    expectContains(errorOf("{\"a\": 1e400}"), "number out of range: 1e400");
    expectContains(errorOf("{\"a\": -" + std::string(500, '9') + "e500}"), "number out of range");
    expectContains(errorOf("{\"a\": NaN}"), "unexpected 'N'");
}

TEST(JsonReader, AFileLargerThanTheLimitIsRefusedBeforeItIsParsed) {
    const std::string path = ::testing::TempDir() + "vo2sim_huge.json";
    {
        std::ofstream out(path, std::ios::binary);
        const std::string chunk(1 << 20, ' ');
        for (int i = 0; i < 65; ++i) out << chunk;
    }
    try {
        KneeModel::load(path);
        ADD_FAILURE() << "accepted";
    } catch (const DataFileError& e) {
        expectContains(e.what(), "more than the 67108864 bytes vo2sim reads");
        EXPECT_EQ(e.getFile(), path);
    }
    std::remove(path.c_str());
}
