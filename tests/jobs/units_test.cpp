// units::DimensionOf and unit expressions: dimensions from the definitions of the SI derived
// units (N = kg m / s^2, J = N m, W = J / s, Hz = 1 / s), factors from the unit definitions
// (1 km/h = 1000 m / 3600 s), and the angle kept apart from pure ratios.
// units.hpp before gtest: <signal.h> (via gtest) defines a macro si_value (siginfo_t's).
#include "common/units.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/params.hpp"
#undef si_value  // this test uses Quantity::si_value, not siginfo_t's

namespace hopstab {
namespace {

Dimension Dim(const std::string& u) {
  auto d = DimensionOf(u);
  EXPECT_TRUE(d.has_value()) << u;
  return d ? *d : Dimension{};
}

TEST(Units, DerivedUnitsHaveTheirDefiningDimensions) {
  EXPECT_EQ(Dim("N"), Dim("kg m/s^2"));
  EXPECT_EQ(Dim("N"), Dim("kg*m*s^-2"));
  EXPECT_EQ(Dim("J"), Dim("N m"));
  EXPECT_EQ(Dim("W"), Dim("J/s"));
  EXPECT_EQ(Dim("Hz"), Dim("1/s"));
  EXPECT_EQ(Dim("N s/m"), Dim("kg/s"));
  EXPECT_EQ(Dim("kg m^2"), Dim("kg*m^2"));
  // A motor constant N / sqrt(W) = kg^(1/2) s^(-1/2).
  EXPECT_EQ(Dim("N/sqrt(W)"), Dim("sqrt(kg/s)"));
  EXPECT_TRUE(Dim("").dimensionless());
  EXPECT_TRUE(Dim("1").dimensionless());
  EXPECT_TRUE(Dim("%").dimensionless());
  EXPECT_NE(Dim("rad"), Dim("1"));  // an angle is not a ratio here
  EXPECT_EQ(Dim("deg/s"), Dim("rad/s"));
  EXPECT_NE(Dim("m"), Dim("m/s"));
}

TEST(Units, FactorsFromTheDefinitions) {
  EXPECT_DOUBLE_EQ(*UnitFactor("km/h"), 1000.0 / 3600.0);
  EXPECT_DOUBLE_EQ(*UnitFactor("kN/m"), 1000.0);
  EXPECT_DOUBLE_EQ(*UnitFactor("cm/s"), 0.01);
  EXPECT_DOUBLE_EQ(*UnitFactor("deg"), std::acos(-1.0) / 180.0);
  EXPECT_DOUBLE_EQ(*UnitFactor("g cm^2"), 1e-7);
  EXPECT_DOUBLE_EQ(*UnitFactor("%"), 0.01);
}

TEST(Units, UnknownAndMalformedUnitsAreRefused) {
  for (const char* u : {"furlong", "m^", "m^x", "m/", "sqrt(sqrt(m))", "m^0", "kg m)"})
    EXPECT_FALSE(DimensionOf(u).has_value()) << u;
}

TEST(Units, MismatchNamesTheUnitsAllowed) {
  EXPECT_EQ(UnitMismatch("cm", "m"), "");
  EXPECT_EQ(UnitMismatch("", "m"), "");
  const std::string why = UnitMismatch("deg", "m");
  EXPECT_NE(why.find("'deg' (angle)"), std::string::npos) << why;
  EXPECT_NE(why.find("units allowed: m, cm, mm, km"), std::string::npos) << why;
}

TEST(Units, InfOnlyWhereAllowed) {
  std::string err;
  EXPECT_FALSE(ParseQuantity("inf", &err).has_value());
  auto q = ParseQuantity("inf m", &err, true);
  ASSERT_TRUE(q.has_value());
  EXPECT_TRUE(std::isinf(q->si_value));
  EXPECT_FALSE(ParseQuantity("nan", &err, true).has_value());
  EXPECT_FALSE(ParseQuantity("-inf", &err, true).has_value());
  ParamSpec unlimited = ParamSpec::Real("l_act_max", "m", "limit").Above(0).AtMost(INFINITY);
  ParamSpec plain = ParamSpec::Real("mass", "kg", "mass").Above(0);
  EXPECT_EQ(unlimited.Check(INFINITY), "");
  EXPECT_NE(plain.Check(INFINITY), "");
  EXPECT_EQ(unlimited.RangeText(), "(0, inf] m");
  EXPECT_EQ(plain.RangeText(), "(0, inf) kg");
}

}  // namespace
}  // namespace hopstab
