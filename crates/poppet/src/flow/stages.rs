//! Unrolled DOP853 stages over the sparse tableau (generated from `tableau.rs`; the zero
//! coefficients are skipped at compile time). Every stage is one call of `f`; a stage
//! outside the model's domain (`None`) ends the trial step.
#![allow(clippy::excessive_precision, clippy::unreadable_literal)]

use super::field::Field;
use super::vector::Vector;

/// Stages 1..12 and the new state; `k[0]` must hold `f(y)`. Returns `y1`.
#[inline(always)]
pub fn step_stages<V: Vector, F: Field<V>>(f: &F, y: &V, h: f64, k: &mut [V; 16]) -> Option<V> {
    let mut ys = *y;
    ys.axpy(h * 0.05260015195876773, &k[0]);
    k[1] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.0197250569845379, &k[0]);
    ys.axpy(h * 0.0591751709536137, &k[1]);
    k[2] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.02958758547680685, &k[0]);
    ys.axpy(h * 0.08876275643042054, &k[2]);
    k[3] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.2413651341592667, &k[0]);
    ys.axpy(h * -0.8845494793282861, &k[2]);
    ys.axpy(h * 0.924834003261792, &k[3]);
    k[4] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.037037037037037035, &k[0]);
    ys.axpy(h * 0.17082860872947386, &k[3]);
    ys.axpy(h * 0.12546768756682242, &k[4]);
    k[5] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.037109375, &k[0]);
    ys.axpy(h * 0.17025221101954405, &k[3]);
    ys.axpy(h * 0.06021653898045596, &k[4]);
    ys.axpy(h * -0.017578125, &k[5]);
    k[6] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.03709200011850479, &k[0]);
    ys.axpy(h * 0.17038392571223998, &k[3]);
    ys.axpy(h * 0.10726203044637328, &k[4]);
    ys.axpy(h * -0.015319437748624402, &k[5]);
    ys.axpy(h * 0.008273789163814023, &k[6]);
    k[7] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.6241109587160757, &k[0]);
    ys.axpy(h * -3.3608926294469414, &k[3]);
    ys.axpy(h * -0.868219346841726, &k[4]);
    ys.axpy(h * 27.59209969944671, &k[5]);
    ys.axpy(h * 20.154067550477894, &k[6]);
    ys.axpy(h * -43.48988418106996, &k[7]);
    k[8] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.47766253643826434, &k[0]);
    ys.axpy(h * -2.4881146199716677, &k[3]);
    ys.axpy(h * -0.590290826836843, &k[4]);
    ys.axpy(h * 21.230051448181193, &k[5]);
    ys.axpy(h * 15.279233632882423, &k[6]);
    ys.axpy(h * -33.28821096898486, &k[7]);
    ys.axpy(h * -0.020331201708508627, &k[8]);
    k[9] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * -0.9371424300859873, &k[0]);
    ys.axpy(h * 5.186372428844064, &k[3]);
    ys.axpy(h * 1.0914373489967295, &k[4]);
    ys.axpy(h * -8.149787010746927, &k[5]);
    ys.axpy(h * -18.52006565999696, &k[6]);
    ys.axpy(h * 22.739487099350505, &k[7]);
    ys.axpy(h * 2.4936055526796523, &k[8]);
    ys.axpy(h * -3.0467644718982196, &k[9]);
    k[10] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 2.273310147516538, &k[0]);
    ys.axpy(h * -10.53449546673725, &k[3]);
    ys.axpy(h * -2.0008720582248625, &k[4]);
    ys.axpy(h * -17.9589318631188, &k[5]);
    ys.axpy(h * 27.94888452941996, &k[6]);
    ys.axpy(h * -2.8589982771350235, &k[7]);
    ys.axpy(h * -8.87285693353063, &k[8]);
    ys.axpy(h * 12.360567175794303, &k[9]);
    ys.axpy(h * 0.6433927460157636, &k[10]);
    k[11] = f.eval(&ys)?;
    let mut y1 = *y;
    y1.axpy(h * 0.054293734116568765, &k[0]);
    y1.axpy(h * 4.450312892752409, &k[5]);
    y1.axpy(h * 1.8915178993145003, &k[6]);
    y1.axpy(h * -5.801203960010585, &k[7]);
    y1.axpy(h * 0.3111643669578199, &k[8]);
    y1.axpy(h * -0.1521609496625161, &k[9]);
    y1.axpy(h * 0.20136540080403034, &k[10]);
    y1.axpy(h * 0.04471061572777259, &k[11]);
    Some(y1)
}

/// The dense-output stages 13..15; `k[12]` must hold `f(y1)`.
#[inline(always)]
pub fn dense_stages<V: Vector, F: Field<V>>(f: &F, y: &V, h: f64, k: &mut [V; 16]) -> Option<()> {
    let mut ys = *y;
    ys.axpy(h * 0.056167502283047954, &k[0]);
    ys.axpy(h * 0.25350021021662483, &k[6]);
    ys.axpy(h * -0.2462390374708025, &k[7]);
    ys.axpy(h * -0.12419142326381637, &k[8]);
    ys.axpy(h * 0.15329179827876568, &k[9]);
    ys.axpy(h * 0.00820105229563469, &k[10]);
    ys.axpy(h * 0.007567897660545699, &k[11]);
    ys.axpy(h * -0.008298, &k[12]);
    k[13] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * 0.03183464816350214, &k[0]);
    ys.axpy(h * 0.028300909672366776, &k[5]);
    ys.axpy(h * 0.053541988307438566, &k[6]);
    ys.axpy(h * -0.05492374857139099, &k[7]);
    ys.axpy(h * -0.00010834732869724932, &k[10]);
    ys.axpy(h * 0.0003825710908356584, &k[11]);
    ys.axpy(h * -0.00034046500868740456, &k[12]);
    ys.axpy(h * 0.1413124436746325, &k[13]);
    k[14] = f.eval(&ys)?;
    let mut ys = *y;
    ys.axpy(h * -0.42889630158379194, &k[0]);
    ys.axpy(h * -4.697621415361164, &k[5]);
    ys.axpy(h * 7.683421196062599, &k[6]);
    ys.axpy(h * 4.06898981839711, &k[7]);
    ys.axpy(h * 0.3567271874552811, &k[8]);
    ys.axpy(h * -0.0013990241651590145, &k[12]);
    ys.axpy(h * 2.9475147891527724, &k[13]);
    ys.axpy(h * -9.15095847217987, &k[14]);
    k[15] = f.eval(&ys)?;
    Some(())
}

/// The 5th- and 3rd-order error estimates of component `i` (unscaled, without the factor h).
#[inline(always)]
pub fn error_components<V: Vector>(k: &[V; 16], i: usize) -> (f64, f64) {
    (
        0.01312004499419488 * k[0].get(i)
            + -1.2251564463762044 * k[5].get(i)
            + -0.4957589496572502 * k[6].get(i)
            + 1.6643771824549864 * k[7].get(i)
            + -0.35032884874997366 * k[8].get(i)
            + 0.3341791187130175 * k[9].get(i)
            + 0.08192320648511571 * k[10].get(i)
            + -0.022355307863886294 * k[11].get(i),
        -0.18980075407240762 * k[0].get(i)
            + 4.450312892752409 * k[5].get(i)
            + 1.8915178993145003 * k[6].get(i)
            + -5.801203960010585 * k[7].get(i)
            + -0.4226823213237919 * k[8].get(i)
            + -0.1521609496625161 * k[9].get(i)
            + 0.20136540080403034 * k[10].get(i)
            + 0.02265179219836082 * k[11].get(i),
    )
}

/// Dense-output coefficient `3 + r` (without the factor h): `sum_j D[r][j] k[j]`.
#[inline(always)]
pub fn dense_coefficient<V: Vector>(k: &[V; 16], r: usize) -> V {
    let mut out = V::zero();
    match r {
        0 => {
            out.axpy(-8.428938276109013, &k[0]);
            out.axpy(0.5667149535193777, &k[5]);
            out.axpy(-3.0689499459498917, &k[6]);
            out.axpy(2.38466765651207, &k[7]);
            out.axpy(2.117034582445028, &k[8]);
            out.axpy(-0.871391583777973, &k[9]);
            out.axpy(2.2404374302607883, &k[10]);
            out.axpy(0.6315787787694688, &k[11]);
            out.axpy(-0.08899033645133331, &k[12]);
            out.axpy(18.148505520854727, &k[13]);
            out.axpy(-9.194632392478356, &k[14]);
            out.axpy(-4.436036387594894, &k[15]);
        }
        1 => {
            out.axpy(10.427508642579134, &k[0]);
            out.axpy(242.28349177525817, &k[5]);
            out.axpy(165.20045171727028, &k[6]);
            out.axpy(-374.5467547226902, &k[7]);
            out.axpy(-22.113666853125306, &k[8]);
            out.axpy(7.733432668472264, &k[9]);
            out.axpy(-30.674084731089398, &k[10]);
            out.axpy(-9.332130526430229, &k[11]);
            out.axpy(15.697238121770845, &k[12]);
            out.axpy(-31.139403219565178, &k[13]);
            out.axpy(-9.35292435884448, &k[14]);
            out.axpy(35.81684148639408, &k[15]);
        }
        2 => {
            out.axpy(19.985053242002433, &k[0]);
            out.axpy(-387.0373087493518, &k[5]);
            out.axpy(-189.17813819516758, &k[6]);
            out.axpy(527.8081592054236, &k[7]);
            out.axpy(-11.57390253995963, &k[8]);
            out.axpy(6.8812326946963, &k[9]);
            out.axpy(-1.0006050966910838, &k[10]);
            out.axpy(0.7777137798053443, &k[11]);
            out.axpy(-2.778205752353508, &k[12]);
            out.axpy(-60.19669523126412, &k[13]);
            out.axpy(84.32040550667716, &k[14]);
            out.axpy(11.99229113618279, &k[15]);
        }
        3 => {
            out.axpy(-25.69393346270375, &k[0]);
            out.axpy(-154.18974869023643, &k[5]);
            out.axpy(-231.5293791760455, &k[6]);
            out.axpy(357.6391179106141, &k[7]);
            out.axpy(93.40532418362432, &k[8]);
            out.axpy(-37.45832313645163, &k[9]);
            out.axpy(104.0996495089623, &k[10]);
            out.axpy(29.8402934266605, &k[11]);
            out.axpy(-43.53345659001114, &k[12]);
            out.axpy(96.32455395918828, &k[13]);
            out.axpy(-39.17726167561544, &k[14]);
            out.axpy(-149.72683625798564, &k[15]);
        }
        _ => {}
    }
    out
}
