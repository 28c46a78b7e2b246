// One RK4 stage of the reduced model, in named steps: twin of `src/reduced/kernel/stage.rs`,
// function for function (each step's derivation is in the twin's doc; docs/REDUCED.md).

// Channel values at this state (stage 1 of a step): displacement channels, then control-current
// changes; the absolute journal positions.
struct Sample { values: array<R, MAX_CHANNELS>, journal: array<R, MAX_AXES> }

// Refresh the rate of each crack's rotated opening, w_kr = ṫ_r δ_k + t_r δ̇_k.
fn rotated_rates(t: u32, fr: ptr<function, Frame>) {
    for (var k = 0u; k < lay.ncr; k++) {
        (*fr).wr[k][0] = st[t].ddelta[k];
        for (var r = 1u; r < 3u; r++) {
            for (var i = 0u; i < 6u; i++) {
                (*fr).wr[k][r][i] = (*fr).td[k][r] * st[t].delta[k][i] + (*fr).t[k][r] * st[t].ddelta[k][i];
            }
        }
    }
}

// x plus the motion the openings cause at a point with the rows gc and gl.
fn add_openings(t: u32, fr: ptr<function, Frame>, gc: u32, gl: u32, x_in: R) -> R {
    var x = x_in;
    for (var k = 0u; k < lay.ncr; k++) {
        for (var r = 0u; r < 3u; r++) {
            let base = gc + 18u * k + 6u * r;
            let lag = gl + 18u * k + 6u * r;
            var dot = R(0.0);
            var l = R(0.0);
            for (var i = 0u; i < 6u; i++) {
                dot += sh[base + i] * st[t].delta[k][i];
                l += sh[lag + i] * (*fr).wr[k][r][i];
            }
            x += (*fr).t[k][r] * dot - l;
        }
    }
    return x;
}

// Step 8: the modal acceleration.
fn modal_acceleration(t: u32, fr: ptr<function, Frame>, eta: ptr<function, array<R, MM>>, v: ptr<function, array<R, MM>>) -> array<R, MM> {
    let nm = lay.nm;
    let nu = 2u * lay.nd;
    let nx = 2u * lay.na;
    var accel: array<R, MM>;
    for (var m = 0u; m < nm; m++) {
        var a = R(0.0);
        for (var n = 0u; n < nm; n++) {
            a -= sh[lay.o_kd + m * nm + n] * (*eta)[n] + sh[lay.o_cd + m * nm + n] * (*v)[n];
        }
        for (var u = 0u; u < nu; u++) {
            a += sh[lay.o_disc + u * nm + m] * (*fr).fu[u] - sh[lay.o_du + m * nu + u] * (*fr).dfu[u];
        }
        for (var b = 0u; b < nx; b++) {
            a += sh[axis_psi_basis(b) + m] * st[t].df[b];
        }
        for (var k = 0u; k < lay.ncr; k++) {
            let opm = crack_pm(k);
            let opd = crack_pd(k);
            for (var r = 0u; r < 3u; r++) {
                let row = 6u * (r * nm + m);
                var pm = R(0.0);
                var pd = R(0.0);
                for (var i = 0u; i < 6u; i++) {
                    pm += sh[opm + row + i] * st[t].delta[k][i];
                    pd += sh[opd + row + i] * (*fr).wr[k][r][i];
                }
                a += (*fr).t[k][r] * pm - pd;
            }
        }
        accel[m] = a;
    }
    return accel;
}

// Step 9: the outputs at a step's first stage.
fn outputs(t: u32, fr: ptr<function, Frame>, eta: ptr<function, array<R, MM>>, smp: ptr<function, Sample>) {
    let nm = lay.nm;
    let nu = 2u * lay.nd;
    let nx = 2u * lay.na;
    let nout = lay.nout;
    for (var o = 0u; o < nout; o++) {
        let ophi = out_phi(o);
        let ogu = out_gu(o);
        let oga = out_ga(o);
        var x = R(0.0);
        for (var m = 0u; m < nm; m++) {
            x += sh[ophi + m] * (*eta)[m];
        }
        for (var u = 0u; u < nu; u++) {
            x += sh[ogu + u] * (*fr).fu[u];
        }
        for (var b = 0u; b < nx; b++) {
            x += sh[oga + b] * st[t].df[b];
        }
        (*smp).values[o] = add_openings(t, fr, out_gc(o), out_gl(o), x);
    }
    for (var a = 0u; a < nx; a++) {
        let x = axis_position(t, fr, a);
        let vv = (*fr).va[a] + axis_residual_velocity(t, fr, a);
        (*smp).values[nout + a] = amb_axis(t, a, x, vv).dip;
        (*smp).journal[a] = traj[t].axis[a].xs + x;
    }
}

fn stage(t: u32, fr: ptr<function, Frame>, seg: ptr<function, Segments>, eta: ptr<function, array<R, MM>>, v: ptr<function, array<R, MM>>, iterations: u32,
         want: bool, smp: ptr<function, Sample>) -> array<R, MM> {
    rigid_inputs(fr, eta, v);
    var am: array<R, 144>;
    var piv: array<u32, 12>;
    if (local_loop(t, fr, seg, iterations, &am, &piv)) {
        opening_rates(t, fr, seg, &am, &piv);
    }
    if (lay.ncr > 0u) {
        amb_corrections(t, fr);
    }
    rotated_rates(t, fr);
    let accel = modal_acceleration(t, fr, eta, v);
    if (want) {
        outputs(t, fr, eta, smp);
    }
    return accel;
}
