//! The paper's numbers (the CoCo-TAMP paper's appendix L, tables 2 and 4): mean and standard
//! deviation over 50 problems per method and layout, for the tables' "paper" columns.

use crate::study::{LAYOUTS, METHODS};

/// Table 2: cumulative planning and execution time, seconds (mean, std), rows in
/// [`METHODS`] order, columns in [`LAYOUTS`] order.
const TIME: [[(f64, f64); 6]; 6] = [
    [
        (1021.5, 377.7),
        (1468.8, 804.5),
        (1771.6, 810.8),
        (2986.0, 1754.0),
        (2367.3, 961.7),
        (4783.0, 3571.1),
    ],
    [
        (488.8, 201.0),
        (823.9, 524.9),
        (751.3, 340.6),
        (1347.2, 1069.2),
        (1201.2, 545.9),
        (1765.5, 943.3),
    ],
    [
        (466.2, 380.69),
        (923.7, 1001.7),
        (814.5, 942.5),
        (2204.5, 2309.9),
        (936.4, 1024.4),
        (3690.8, 4342.5),
    ],
    [
        (362.6, 178.6),
        (753.8, 513.5),
        (566.3, 488.7),
        (992.0, 975.1),
        (802.4, 899.6),
        (1816.0, 3015.6),
    ],
    [
        (533.8, 299.3),
        (1055.0, 663.5),
        (1461.0, 1852.2),
        (1167.4, 758.0),
        (1056.5, 709.6),
        (2162.8, 3092.1),
    ],
    [
        (362.8, 220.1),
        (926.2, 882.7),
        (667.3, 795.7),
        (1116.2, 1007.9),
        (547.5, 370.4),
        (2005.3, 2991.1),
    ],
];

/// Table 4: number of replans (mean, std), same order.
const REPLANS: [[(f64, f64); 6]; 6] = [
    [
        (20.4, 8.7),
        (31.7, 17.1),
        (33.1, 14.8),
        (53.5, 26.9),
        (38.9, 15.1),
        (70.5, 40.6),
    ],
    [
        (13.9, 6.5),
        (28.0, 16.2),
        (21.4, 9.3),
        (35.5, 16.6),
        (29.7, 12.6),
        (45.7, 21.8),
    ],
    [
        (13.3, 10.6),
        (24.6, 21.3),
        (18.9, 18.1),
        (40.4, 32.6),
        (19.1, 16.5),
        (49.1, 44.3),
    ],
    [
        (11.5, 6.3),
        (24.9, 13.7),
        (15.9, 10.4),
        (27.6, 13.9),
        (20.6, 19.8),
        (35.2, 25.0),
    ],
    [
        (15.0, 9.3),
        (33.7, 21.7),
        (39.8, 49.5),
        (36.1, 22.5),
        (27.1, 18.5),
        (41.2, 26.3),
    ],
    [
        (10.9, 7.0),
        (30.17, 25.7),
        (19.1, 21.1),
        (30.8, 23.4),
        (15.4, 11.1),
        (36.2, 25.4),
    ],
];

fn cell(table: &[[(f64, f64); 6]; 6], method: &str, layout: &str) -> Option<(f64, f64)> {
    let m = METHODS.iter().position(|x| *x == method)?;
    let l = LAYOUTS.iter().position(|x| *x == layout)?;
    Some(table[m][l])
}

/// The paper's cumulative time for a method and layout.
pub fn time(method: &str, layout: &str) -> Option<(f64, f64)> {
    cell(&TIME, method, layout)
}

/// The paper's replans for a method and layout.
pub fn replans(method: &str, layout: &str) -> Option<(f64, f64)> {
    cell(&REPLANS, method, layout)
}

#[cfg(test)]
mod tests {
    #[test]
    fn cells_are_looked_up_by_name() {
        assert_eq!(super::time("baseline", "4/8"), Some((1021.5, 377.7)));
        assert_eq!(super::replans("mcqa+co-model", "8/32"), Some((35.2, 25.0)));
        assert_eq!(super::time("oracle", "4/8"), None);
    }
}
