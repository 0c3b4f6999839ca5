//! Property-based fuzzing of every parser of user files: random bytes and randomly mutated
//! valid files must give a result or an error, never a panic. `PROPTEST_CASES` raises the
//! number of inputs (the README gives the count of the last long run).

use std::path::Path;

use hexcal::io;
use proptest::prelude::*;

use crate::common::strategies::{cases, mutated};

const DMIS: &str = "FILNAM/'x'\nUNITS/INCH, ANGDEC\n$$ c\nFA(PL1_MITTE) = FEAT/CIRCLE, INNER, CART, $\n  1.0, 2.0, 3.0, 0, 0, 1, 0.2\nFA(P) = FEAT/POINT, POL, 2.0, 90, 1.0, 0, 0, 1\nFA(E) = FEAT/PLANE, CART, 1, 2, 3, 0, 0, 1\nENDFIL\n";
const FEATURES_CSV: &str = "pose,feature,x,y,z,i,j,k,d\nbase,base_plane,1,2,3,,,,\n,base_center,0,0,0,,,,4\n7,platform_plane,1,2,3,0,0,1,\n";
const CALYPSO: &str = "planid\tid\ttype\tactual\tfeatureid\np\tA.X\txValue\t1.5\tA\np\tA.Y\tyValue\t2.5\tA\np\tA.Z\tzValue\t3.5\tA\nEND\n";
const ROBOT: &str = include_str!("../../assets/robots/sspm.toml");
const MEASUREMENTS: &str = include_str!("../../assets/datasets/sspm-demo/measurements.csv");
/// A measurement CSV of commanded poses with quaternions, one of them far from unit norm.
const QUATERNIONS: &str = "# mocap\npose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,qx,z,qy,qz,qw\n1,0,0,100,0,0,0.1,0.1,0,0,100.2,0,0.05,0.9987\n2,1,0,100,0.01,0,0,1,0,0.005,100,0,0,1.5\n";
/// A small QIF 3 results file: units, items, a plane with points and its fit, a circle, a
/// cylinder and a point, and a characteristic actual to skip.
const QIF: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<QIFDocument xmlns="http://qifstandards.org/xsd/qif3" versionQIF="3.0.0">
 <FileUnits><PrimaryUnits><LinearUnit><SIUnitName>meter</SIUnitName><UnitName>inch</UnitName>
  <UnitConversion><Factor>0.0254</Factor></UnitConversion></LinearUnit></PrimaryUnits></FileUnits>
 <Features><FeatureItems>
  <PlaneFeatureItem id="1"><FeatureName>GRUND_EBENE</FeatureName></PlaneFeatureItem>
  <CircleFeatureItem id="2"><FeatureName>PL1_MITTE &amp; A</FeatureName></CircleFeatureItem>
  <CylinderFeatureItem id="3"><FeatureName>C</FeatureName></CylinderFeatureItem>
  <PointFeatureItem id="4"><FeatureName>P</FeatureName></PointFeatureItem>
 </FeatureItems></Features>
 <MeasurementsResults><MeasurementResultsSet><MeasurementResults><MeasuredFeatures><FeatureActuals>
  <PlaneFeatureActual id="10"><FeatureItemId>1</FeatureItemId><PointList>
   <MeasurePoint><Point>0 0 1</Point></MeasurePoint><MeasurePoint><Point>1 0 1</Point></MeasurePoint>
   <MeasurePoint><Point>0 1 1</Point></MeasurePoint></PointList>
   <Location>0.3 0.3 1</Location><Normal>0 0 1</Normal></PlaneFeatureActual>
  <CircleFeatureActual id="11"><FeatureItemId>2</FeatureItemId><Location>1 2 3</Location><Normal>0 0 1</Normal><Diameter>0.2</Diameter></CircleFeatureActual>
  <CylinderFeatureActual id="12"><FeatureItemId>3</FeatureItemId><Axis><AxisPoint>1 1 1</AxisPoint><Direction>0 0 1</Direction></Axis><Diameter>1</Diameter></CylinderFeatureActual>
  <PointFeatureActual id="13"><FeatureItemId>4</FeatureItemId><Location>4 5 6</Location></PointFeatureActual>
  <FlatnessCharacteristicActual id="14"><Value>0.001</Value></FlatnessCharacteristicActual>
 </FeatureActuals></MeasuredFeatures></MeasurementResults></MeasurementResultsSet></MeasurementsResults>
</QIFDocument>
"#;
const LABELS: &str = "base_plane = \"GRUND_EBENE*\"\nplatform_center = \"PL{pose}_MITTE\"\n";

fn all_parsers(text: &str) {
    let p = Path::new("fuzz.txt");
    let _ = io::features::parse_features(text, p);
    let _ = io::features::parse_dmis(text, p);
    let _ = io::features::parse_features_csv(text, p);
    let _ = io::features::parse_calypso(text, Path::new("fuzz_07_chr.txt"));
    let _ = io::features::parse_label_map(text, p);
    let _ = io::qif::parse_qif(text, p);
    if let Ok(doc) = io::parse_robot(text, p) {
        let _ = doc
            .robot
            .forward_kinematics(&doc.robot.inverse_kinematics(&doc.robot.home));
    }
    let robot = io::parse_robot(ROBOT, p)
        .expect("the shipped robot parses")
        .robot;
    let _ = io::parse_measurements(text, p, &robot);
    let _ = io::accuracy::parse_commanded_poses(text, p);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(3000), ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        all_parsers(&text);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        all_parsers(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn mutated_dmis_never_panics(text in mutated(DMIS)) {
        all_parsers(&text);
    }

    #[test]
    fn mutated_features_csv_never_panics(text in mutated(FEATURES_CSV)) {
        all_parsers(&text);
    }

    #[test]
    fn mutated_qif_never_panics(text in mutated(QIF)) {
        all_parsers(&text);
    }

    #[test]
    fn mutated_calypso_never_panics(text in mutated(CALYPSO)) {
        all_parsers(&text);
    }

    #[test]
    fn mutated_robot_and_labels_never_panic(robot in mutated(ROBOT), labels in mutated(LABELS)) {
        all_parsers(&robot);
        all_parsers(&labels);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(300), ..ProptestConfig::default() })]

    #[test]
    fn mutated_measurements_never_panic(text in mutated(MEASUREMENTS)) {
        all_parsers(&text);
    }

    #[test]
    fn mutated_quaternion_measurements_never_panic(text in mutated(QUATERNIONS)) {
        all_parsers(&text);
    }
}
