// Residual generators of the localisation as DATA (config/residuals.yaml; SPEC.md section 3).
// Each residual names
//  - the constraint set of the constraint model (config/tractor_model.yaml) it evaluates,
//    checked at load with the structural analysis: the set must be structurally
//    overdetermined and every constraint of it must take part in the redundancy (all in the
//    over-determined part M+ of its Dulmage-Mendelsohn decomposition), and it must exist in
//    every semantic state the residual is declared for (no constraint dropped there);
//  - the sensors it needs (derived: the sensors of its measurement constraints, mapped to the
//    supervisor's sensor names, e.g. the model's `laser` -> `laser_rows`);
//  - its noise normalisation z = r / sqrt(sigma^2 + (sigma_rel m)^2 + (sigma_steer |theta| m)^2
//    + (gps_factor sigma_gps)^2), m the magnitude of the compared signal (turn rate,
//    distance), theta the steering angle, sigma_gps the GPS sigma of the fix used;
//  - its test (cusum | glr | chi_square) with the designed change (mu1 in sigma, or the
//    covariance inflation lambda) and the target mean time between false alarms (s), from
//    which the threshold is computed (hypothesis_tests.hpp).
// The fault signature matrix (residuals x sensors) is derived from the generators
// (ResidualModel::deriveSignatures): per fault mode of a sensor (signature_design), the
// residuals its design fault moves detectably; a sensor's column is the union of its modes.
// Isolation: the single sensor fault one of whose modes covers the alarms and best explains
// them (fewest active residuals of the mode not in alarm, then the mode's rank); ties are
// ambiguous. ROS-free.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "orchard_localisation/constraint_model.hpp"
#include "orchard_localisation/hypothesis_tests.hpp"
#include "orchard_localisation/isolation.hpp"
#include "orchard_localisation/residual_generator.hpp"

namespace orchard_localisation {

/// How a residual is generated. `sequential`: from the constraint equations of its set by
/// the generic generator (residual_generator.hpp). The others are observer residuals: the
/// EKF (or the row-line association) is their generator.
enum class ResidualKind {
  kSequential,       ///< generic sequential generation along a matching of its set
  kGpsInnovation,    ///< GPS vs dead reckoning: the EKF's GPS innovation (NIS, 2 dof)
  kLateralGpsLaser,  ///< GPS cross-row offset vs laser row offset (same mapped row)
  kRowInnovation,    ///< laser row-line innovation vs map prediction (NIS, 2 dof)
  kAlongGpsLaser,    ///< GPS along-row position vs the trees seen whole (TreeBearing)
};

/// The scalar a vector residual of a sequential generator is tested on.
enum class ResidualComponent {
  kValue,        ///< the (scalar) residual itself
  kAlongMotion,  ///< the component along the predicted displacement over the window
};
std::string toString(ResidualKind k);
std::optional<ResidualKind> residualKindFromString(const std::string& s);

enum class TestKind { kCusum, kGlr, kChiSquare };
std::string toString(TestKind k);

struct Normalisation {
  double sigma = 0.0;        ///< constant part (units of the residual)
  double sigma_rel = 0.0;    ///< relative to the magnitude of the compared signal
  double sigma_steer = 0.0;  ///< per rad of |steering angle|, relative to the magnitude
  double gps_factor = 0.0;   ///< times the GPS sigma of the fix used
  /// The standard deviation for a sample (see the header comment).
  double stddev(double magnitude, double steering, double sigma_gps) const;
};

struct ResidualSpec {
  std::string name;
  ResidualKind kind = ResidualKind::kGpsInnovation;
  /// Sequential residuals: the plan derived from the set (the residual equation may be
  /// named with `residual_equation`), and the component tested.
  std::optional<GeneratorPlan> plan;
  ResidualComponent component = ResidualComponent::kValue;
  std::vector<std::string> constraints;  ///< constraint names of the model
  std::vector<std::string> sensors;      ///< needed (supervisor names), derived
  /// The sensors whose design fault moves the residual's test (derived, see
  /// ResidualModel::deriveSignatures); the structural one (= sensors) until then.
  std::vector<std::string> signature;
  /// Per sensor of the set: the design fault's response in units of the residual's noise
  /// (NaN: not computable -- no equation or no plan -- the sensor stays in the signature).
  std::vector<std::pair<std::string, double>> response;
  double detectable_response = 0.0;  ///< the least response the test detects (derived)
  /// Observer residuals: the generator plan of the same set, if it has one, evaluated over
  /// one update interval 1/rate to derive the signature (how a fault enters the innovation
  /// between corrections).
  std::optional<GeneratorPlan> design_plan;
  /// The plan the signature is derived with: `plan` (sequential) or `design_plan`.
  const GeneratorPlan* designPlan() const {
    return plan ? &*plan : design_plan ? &*design_plan : nullptr;
  }
  std::vector<std::string> semantic_states;  ///< where it exists
  double rate = 10.0;                        ///< Hz, samples per second (for the ARL)
  double window = 0.1;                       ///< s, averaging window of one sample
  double min_speed = 0.0;                    ///< m/s, below this no sample (turn/speed)
  Normalisation normalisation;
  TestKind test = TestKind::kCusum;
  double change = 3.0;                  ///< mu1 (sigma) or lambda (chi_square)
  double false_alarm_interval = 3.6e5;  ///< s, target mean time between false alarms
  int glr_window = 20;
  int dof = 2;                    ///< chi_square
  bool single_sample = false;     ///< chi_square: also a per-sample NIS threshold
  double hysteresis = 0.5;        ///< lower threshold = this x threshold
  double hold = 0.5;              ///< s below the lower threshold before H0
  double cap = 2.0;               ///< statistic cap = cap x threshold (0 = none)
  double threshold = 0.0;         ///< derived from false_alarm_interval
  double single_threshold = 0.0;  ///< derived (chi_square, single_sample)
  std::string source;             ///< "file:line" of the entry
};

/// The test of one residual (CUSUM, GLR or chi-square CUSUM), built from its spec.
class ResidualTest {
 public:
  explicit ResidualTest(const ResidualSpec& spec);
  /// One sample: z (scalar tests) or the NIS (chi_square).
  TestDecision update(double sample);
  void reset();
  const TestDecision& last() const;
  double statistic() const { return last().statistic; }
  bool alarm() const { return last().decision == Hypothesis::kH1; }

 private:
  TestKind kind_;
  std::optional<CusumTest> cusum_;
  std::optional<GlrTest> glr_;
  std::optional<ChiSquareTest> chi_;
};

/// What the signatures are derived for (config/residuals.yaml `signature_design`): the
/// smallest faults per sensor the diagnosis must find -- one or more fault modes per sensor
/// (a GPS step and a GPS ramp enter different residuals), in the order of preference -- and
/// the drives it must find them in.
struct SignatureDesign {
  struct Fault {
    enum class Shape { kOffset, kScale, kRamp };
    std::string sensor;  ///< supervisor name
    std::string name;    ///< the mode's name ("offset", "scale", "ramp")
    /// offset: + size (a step); scale: x (1 + size); ramp: + size x t (size per second)
    Shape shape = Shape::kOffset;
    double size = 0.0;
  };
  struct Point {
    std::string name;
    double speed = 0.0, steering = 0.0;  ///< m/s, rad
  };
  std::vector<Fault> faults;
  std::vector<Point> points;
  double gps_sigma = 0.0;  ///< m, the fixes' sigma at design (the noise model's sigma_gps)
};

/// One way a sensor fails, and the residuals it moves (derived): a design fault mode of
/// the sensor, for a position in one direction (along or across the motion). A sensor's
/// column of the signature matrix is the union of its modes.
struct FaultMode {
  std::string sensor;           ///< supervisor name
  std::string name;             ///< e.g. "offset across", "ramp along", "scale"
  std::size_t rank = 0;         ///< the design fault's place among the sensor's modes (0 = first)
  std::vector<bool> residuals;  ///< per residual: moved detectably (or structurally)
};

struct ResidualModel {
  std::vector<std::string> sensors;  ///< fault columns (supervisor sensor names)
  std::vector<ResidualSpec> residuals;
  FaultSignatureMatrix signatures;  ///< residuals x sensors, from the constraint sets
  /// The fault modes behind the columns (derived with the signatures; empty until then):
  /// isolation scores a sensor by its best-explaining mode.
  std::vector<FaultMode> modes;
  /// residuals x sensors: the sensors whose data a residual reads (its `sensors`, weak ones
  /// included). An alarm of a residual that reads an excluded sensor is explained by it.
  FaultSignatureMatrix reads;
  double confirm_time = 0.3;  ///< s an ambiguous alarm pattern is held before acting
  SignatureDesign design;
  /// Supervisor sensor -> the known variable its measurement constraint's equation reads
  /// (e.g. gps -> R_gps); sensors without an equation (the laser rows) are absent.
  std::vector<std::pair<std::string, std::string>> sensor_knowns;
  /// Constraint-model sensor -> supervisor sensor (model_sensors; identity if absent).
  std::vector<std::pair<std::string, std::string>> model_sensors;
  /// Data checks: a sensor silent (or without returns in the rows) longer than this is
  /// faulty (H1, isolated by construction).
  std::vector<std::pair<std::string, double>> data_timeouts;
  std::string source;

  /// Loads and validates (orchard_common::DataFileError naming file:line, field, value).
  /// `supervisor_sensors`: the automaton's sensor names (the signature columns must be
  /// among them).
  static ResidualModel loadFile(const std::string& path, const ConstraintModel& model,
                                const std::vector<std::string>& supervisor_sensors);
  static ResidualModel loadString(const std::string& text, const std::string& source,
                                  const ConstraintModel& model,
                                  const std::vector<std::string>& supervisor_sensors);

  /// Derives every residual's signature for the vehicle (wheelbase, track, metres per
  /// count, lever arm): a sensor is in it iff its design fault, at some design drive, moves
  /// the tested quantity by at least `detectable_response` noise units -- for a CUSUM the
  /// designed change / 2 (the statistic's drift turns positive), for a chi-square CUSUM
  /// sqrt(dof ln(lambda) / (1 - 1/lambda) - dof), for a GLR 1. Computed by running the
  /// residual's generator plan on the design drive with and without the fault. Sensors
  /// that cannot be evaluated stay in (structural). Rebuilds `signatures`; a residual left
  /// with no sensor, or two sensors left indistinguishable, is a DataFileError.
  void deriveSignatures(const EquationContext& vehicle);
  /// `signatures` and `reads` from the residuals' `signature` and `sensors` lists.
  void rebuildMatrices();

  std::optional<std::size_t> residualIndex(const std::string& name) const;
  std::optional<std::size_t> sensorIndex(const std::string& name) const;
  /// True if the residual exists in `semantic` with all of `usable` sensors it needs.
  bool exists(std::size_t residual, const std::string& semantic,
              const std::vector<std::string>& present) const;
};

/// The residual set of one sensor set and semantic state against the structure: the
/// sensor-fault isolability classes all MSO sets of the model variant give (a sensor's
/// fault is a fault of its measurement constraints) and those the active residuals'
/// (derived) signatures give. `complete`: equal -- the residuals isolate what the
/// structure allows.
struct VariantIsolability {
  std::vector<std::string> present;  ///< supervisor sensor names
  std::string semantic;
  std::vector<std::string> active;  ///< residuals existing in the variant
  std::vector<std::vector<std::string>> structural_classes, residual_classes;
  std::vector<std::string> undetectable;  ///< present sensors no active residual sees
  bool complete = false;
};
VariantIsolability isolabilityOf(const ResidualModel& residuals, const ConstraintModel& model,
                                 const std::vector<std::string>& present,
                                 const std::string& semantic);

/// Isolation by cover (see the header comment). alarms/active per residual; `excluded` per
/// sensor (columns of already excluded sensors are not candidates, and residuals that
/// involve them -- read their data, per `reads` if given, else per the signature -- are
/// taken as explained and removed from the pattern first: what an excluded sensor outputs
/// says nothing about the others).
struct CoverDiagnosis {
  Diagnosis diagnosis;                 ///< candidates: covering single faults, best first
  std::optional<std::size_t> best;     ///< unique best-explaining sensor
  std::vector<bool> effective_alarms;  ///< the pattern after removing explained residuals
};
/// True if the residual (a row of `reads`) reads a sensor that is `excluded` (per column),
/// `except` that one: its alarm is then explained by that sensor and says nothing of the
/// others (the isolation, and the re-inclusion of another sensor).
bool readsAnExcludedSensor(const FaultSignatureMatrix& reads, std::size_t residual,
                           const std::vector<bool>& excluded,
                           std::optional<std::size_t> except = std::nullopt);
/// `modes` (optional): the sensors' fault modes. A sensor then covers the alarms if one of
/// its modes does, and scores by its best covering mode: fewest silent active residuals of
/// the mode, then the mode's rank (a sensor's first design fault is preferred to its later
/// ones on equal evidence). Without modes every column is one mode of rank 0.
CoverDiagnosis isolateByCover(const FaultSignatureMatrix& m, const std::vector<bool>& alarms,
                              const std::vector<bool>& active, const std::vector<bool>& excluded,
                              const FaultSignatureMatrix* reads = nullptr,
                              const std::vector<FaultMode>* modes = nullptr);

/// The tested scalar of a sequential generator's sample and the magnitude of the compared
/// signal (for the normalisation): kValue: r(0), |predicted(0)|; kAlongMotion: r . u with u
/// the unit predicted displacement, and its length. NaN if undefined (no motion).
std::pair<double, double> testedComponent(const GeneratorSample& s, ResidualComponent c);

// ---- residual maths (pure functions, used by the localiser; tested on constructed inputs)

/// Steering-model turn rate v tan(theta) / L (the prediction's motion model).
double steeringTurnRate(double v, double theta, double wheelbase);
/// Wheel-difference turn rate (dR - dL) / (track dt).
double wheelTurnRate(double d_left, double d_right, double track, double dt);
/// Signed offset of a point from the line (p0, direction d), + = left of d.
double lineOffset(const Eigen::Vector2d& p, const Eigen::Vector2d& p0, const Eigen::Vector2d& d);

}  // namespace orchard_localisation
