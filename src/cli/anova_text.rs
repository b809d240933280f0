//! The ANOVA and its Tukey-Kramer pairs as the command line prints them
//! (`task` per measure, `teleop` on the tracking error): one line of
//! `F(df_model, df_error)`, p and partial η², then a line a pair.

use crate::eval::stats::Anova;

/// How a pair's difference of means is printed: times `scale`, with
/// `decimals`, followed by `unit`.
#[derive(Clone, Copy, Debug)]
pub struct Difference {
    pub scale: f64,
    pub decimals: usize,
    pub unit: &'static str,
}

/// Which pairs get a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairsShown {
    All,
    /// Only those significant at the paper's α.
    Significant,
}

/// `label: F(3,24) = 4.21, p = 0.0160, partial η² = 0.345`, then
/// `  traditional – similarity: +1.23 mm, p = 0.0120 *` for each pair shown
/// (the star marks a significant one).
pub fn anova_lines(
    label: &str,
    anova: &Anova,
    difference: Difference,
    shown: PairsShown,
) -> Vec<String> {
    let mut lines = vec![format!(
        "{label}: F({},{}) = {:.2}, p = {:.4}, partial η² = {:.3}",
        anova.df_model, anova.df_error, anova.f, anova.p, anova.partial_eta_squared
    )];
    let Difference {
        scale,
        decimals,
        unit,
    } = difference;
    lines.extend(
        anova
            .tukey
            .iter()
            .filter(|t| shown == PairsShown::All || t.significant)
            .map(|t| {
                format!(
                    "  {} – {}: {:+.decimals$} {unit}, p = {:.4}{}",
                    t.a.name(),
                    t.b.name(),
                    t.diff_m * scale,
                    t.p,
                    if t.significant { " *" } else { "" }
                )
            }),
    );
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::PerModel;

    #[test]
    fn one_line_of_f_then_one_a_pair_shown() -> Result<(), crate::eval::stats::StatsError> {
        // The ANOVA reference table of tests/reference/stats_reference.py.
        let table: Vec<PerModel<f64>> = [
            [0.041, 0.024, 0.022, 0.019],
            [0.036, 0.027, 0.025, 0.024],
            [0.052, 0.031, 0.030, 0.026],
            [0.047, 0.030, 0.028, 0.031],
            [0.039, 0.022, 0.021, 0.020],
        ]
        .into_iter()
        .map(PerModel)
        .collect();
        let anova = crate::eval::stats::anova_two_way(&table)?;
        let mm = Difference {
            scale: 1e3,
            decimals: 2,
            unit: "mm",
        };
        let all = anova_lines("ANOVA", &anova, mm, PairsShown::All);
        assert_eq!(all.len(), 7);
        assert_eq!(
            all[0],
            "ANOVA: F(3,12) = 60.57, p = 0.0000, partial η² = 0.938"
        );
        // traditional − similarity: 43.0 − 26.8 = +16.20 mm, significant.
        assert!(
            all[1].starts_with("  traditional – similarity: +16.20 mm, p = "),
            "{}",
            all[1]
        );
        assert!(all[1].ends_with(" *"), "{}", all[1]);
        let significant = anova_lines("ANOVA", &anova, mm, PairsShown::Significant);
        let starred = all.iter().filter(|l| l.ends_with(" *")).count();
        assert_eq!(significant.len(), 1 + starred);
        assert!(significant[1..].iter().all(|l| l.ends_with(" *")));
        assert!(starred < 6, "some pair is not significant");
        Ok(())
    }
}
