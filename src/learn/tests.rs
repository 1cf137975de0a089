//! One episode of each learner against the pseudo-code computed by hand (f64, on the host).

use super::*;
use crate::backend::Backend;
use crate::env::Env;
use crate::env::{EnvKind, Step};
use crate::param::{
    host, host_param, AnyPolicy, AnyValue, FourierBasis, FourierValue, Init, LinearPolicy, MlpSpec, NoValue,
};
use rand::SeedableRng;
use std::sync::{Arc, Mutex};

/// A 3-step episode with fixed observations and rewards that records the actions it is given.
struct ScriptedEnv {
    obs: Vec<[f32; 2]>,
    rewards: Vec<f64>,
    /// End by termination (true) or by the time limit (false).
    terminal: bool,
    t: usize,
    actions: Arc<Mutex<Vec<usize>>>,
    /// Unused: the script ends the episode.
    clock: crate::env::Clock,
}

impl Env for ScriptedEnv {
    fn spec(&self) -> &'static crate::env::EnvSpec {
        EnvKind::Cartpole.spec()
    }
    fn clock(&self) -> &crate::env::Clock {
        &self.clock
    }
    fn observation_dim(&self) -> usize {
        2
    }
    fn reset(&mut self, _rng: &mut rand::rngs::StdRng) {
        self.t = 0;
    }
    fn step(&mut self, action: crate::env::Action) -> Step {
        self.actions.lock().expect("lock").push(action.index());
        let reward = self.rewards[self.t];
        self.t += 1;
        let end = self.t == self.rewards.len();
        Step {
            reward,
            terminated: end && self.terminal,
            truncated: end && !self.terminal,
        }
    }
    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(&self.obs[self.t]);
    }
    fn state(&self) -> Vec<f64> {
        vec![]
    }
    fn set_state(&mut self, _: &[f64]) {}
    fn elapsed_steps(&self) -> usize {
        self.t
    }
}

const OBS: [[f32; 2]; 4] = [[0.2, -0.5], [0.6, 0.1], [-0.3, 0.9], [0.8, -0.7]];
const REWARDS: [f64; 3] = [1.0, 0.5, 2.0];
const THETA0: [f32; 4] = [0.4, -0.3, -0.2, 0.5];
const W0: [f32; 5] = [0.1, -0.2, 0.3, 0.05, -0.15];
const ALPHA_THETA: f64 = 0.05;
const ALPHA_W: f64 = 0.02;
const GAMMA: f64 = 0.9;

fn basis() -> FourierBasis {
    FourierBasis::uncoupled(2, vec![-1.0, -1.0], vec![1.0, 1.0])
}

/// The pseudo-code's quantities in f64.
struct Hand {
    theta: Vec<f64>, // [2 actions × 2]
    w: Vec<f64>,
}

impl Hand {
    fn new() -> Self {
        Hand {
            theta: THETA0.iter().map(|&x| x as f64).collect(),
            w: W0.iter().map(|&x| x as f64).collect(),
        }
    }
    fn phi(s: &[f32; 2]) -> Vec<f64> {
        let mut out = Vec::new();
        basis().features(s, &mut out);
        out.iter().map(|&x| x as f64).collect()
    }
    fn v(&self, s: &[f32; 2]) -> f64 {
        Self::phi(s).iter().zip(&self.w).map(|(a, b)| a * b).sum()
    }
    fn pi(&self, s: &[f32; 2]) -> [f64; 2] {
        let h: Vec<f64> = (0..2)
            .map(|a| self.theta[2 * a] * s[0] as f64 + self.theta[2 * a + 1] * s[1] as f64)
            .collect();
        let m = h[0].max(h[1]);
        let e = [(h[0] - m).exp(), (h[1] - m).exp()];
        [e[0] / (e[0] + e[1]), e[1] / (e[0] + e[1])]
    }
    /// ∇_θ ln π(a|s) = φ(s,a) − Σ_b π(b|s) φ(s,b)
    fn grad_log_pi(&self, s: &[f32; 2], a: usize) -> Vec<f64> {
        let pi = self.pi(s);
        let mut g = vec![0.0; 4];
        for b in 0..2 {
            for j in 0..2 {
                g[2 * b + j] = ((a == b) as u8 as f64 - pi[b]) * s[j] as f64;
            }
        }
        g
    }
}

/// Every test runs on both CPU backends.
const BACKENDS: [Backend; 2] = [Backend::Ndarray, Backend::Flex];

fn agent(backend: Backend) -> Agent {
    let dev = backend.train_device();
    let policy = LinearPolicy::from_theta(THETA0.to_vec(), 2, 2, false, &dev);
    let value = FourierValue::from_w(W0.to_vec(), basis(), &dev);
    Agent::one(
        AnyPolicy::Linear(policy),
        AnyValue::Fourier(value),
        PolicyForm::SOFTMAX,
        OptimizerKind::Sgd,
        ALPHA_THETA,
        ALPHA_W,
        &dev,
    )
}

fn run(learner: &mut dyn Learner, terminal: bool) -> (Vec<usize>, Vec<f64>, Vec<f64>, EpisodeStats) {
    let results: Vec<_> = BACKENDS.iter().map(|&b| run_on(b, learner, terminal)).collect();
    // The backends agree with each other to rounding (each is checked against the pseudo-code).
    assert_eq!(results[0].0, results[1].0, "actions differ between backends");
    for (g, e) in results[0].1.iter().zip(&results[1].1) {
        assert!((g - e).abs() < 1e-6, "ndarray {g} vs flex {e}");
    }
    results.into_iter().next().expect("two backends")
}

/// A lane on the scripted episode, and the actions it will be given.
fn scripted_lane(terminal: bool) -> (Lane, Arc<Mutex<Vec<usize>>>) {
    let actions = Arc::new(Mutex::new(Vec::new()));
    let env = ScriptedEnv {
        obs: OBS.to_vec(),
        rewards: REWARDS.to_vec(),
        terminal,
        t: 0,
        actions: actions.clone(),
        clock: crate::env::Clock::new(usize::MAX),
    };
    let lane =
        Lane::new(0, 0, 0, Box::new(env), GAMMA, Behaviour::default()).with_rng(rand::rngs::StdRng::seed_from_u64(11));
    (lane, actions)
}

fn run_on(
    backend: Backend,
    learner: &mut dyn Learner,
    terminal: bool,
) -> (Vec<usize>, Vec<f64>, Vec<f64>, EpisodeStats) {
    let (mut lane, actions) = scripted_lane(terminal);
    let mut agent = agent(backend);
    let stats = lanes::episode(learner, &mut agent, &mut lane);
    let Some((AnyPolicy::Linear(policy), AnyValue::Fourier(value))) = agent.modules() else {
        panic!("a linear agent alone");
    };
    let theta = host(policy.theta.val()).into_iter().map(|x| x as f64).collect();
    let w = host(value.w.val()).into_iter().map(|x| x as f64).collect();
    let actions = actions.lock().expect("lock").clone();
    (actions, theta, w, stats)
}

fn assert_close(got: &[f64], expected: &[f64], what: &str) {
    assert_eq!(got.len(), expected.len());
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        assert!(
            (g - e).abs() < 2e-6,
            "{what}[{i}]: Burn {g} vs pseudo-code {e}\n  got {got:?}\n  expected {expected:?}"
        );
    }
}

fn reinforce(update: UpdateMode, truncation: Truncation, gamma_t: bool) -> Reinforce {
    Reinforce {
        baseline: true,
        update,
        truncation,
        gamma_t,
        study: StudyCode::default(),
        pad_to: None,
    }
}

/// Algorithm 1, by hand, for the actions the learner took.
fn hand_reinforce(actions: &[usize], update: UpdateMode, bootstrap: bool, gamma_t: bool) -> Hand {
    let b = if bootstrap { Hand::new().v(&OBS[3]) } else { 0.0 };
    hand_reinforce_with(actions, update, &returns(&REWARDS, GAMMA, b), gamma_t)
}

/// Algorithm 1 by hand with the returns `g`.
fn hand_reinforce_with(actions: &[usize], update: UpdateMode, g: &[f64], gamma_t: bool) -> Hand {
    let mut hand = Hand::new();
    let start = Hand::new();
    for t in 0..3 {
        // step mode: δ and ∇ at the current parameters; episode mode: at the episode's start
        let at = if update == UpdateMode::Step { &hand } else { &start };
        let delta = g[t] - at.v(&OBS[t]);
        let phi = Hand::phi(&OBS[t]);
        let glp = at.grad_log_pi(&OBS[t], actions[t]);
        let i = if gamma_t { GAMMA.powi(t as i32) } else { 1.0 };
        for (wk, pk) in hand.w.iter_mut().zip(&phi) {
            *wk += ALPHA_W * delta * pk;
        }
        for (tk, gk) in hand.theta.iter_mut().zip(&glp) {
            *tk += ALPHA_THETA * i * delta * gk;
        }
    }
    hand
}

/// The study's return on a hand-made 3-step episode: r = (1, 2, 4), γ = 0.5, so
/// G_0 = γ^{−1}·2 + γ^0·4 = 8, G_1 = γ^{−2}·4 = 16, G_2 = 0 (the book's: 3, 4, 4).
#[test]
fn the_shifted_return_of_a_three_step_episode() {
    assert_eq!(shifted_returns(&[1.0, 2.0, 4.0], 0.5), vec![8.0, 16.0, 0.0]);
    assert_eq!(shifted_returns(&[], 0.5), Vec::<f64>::new());
    assert_eq!(returns(&[1.0, 2.0, 4.0], 0.5, 0.0), vec![3.0, 4.0, 4.0]);
}

/// The study's cosine cycle at n = 0, T_max/2, T_max and 2·T_max.
#[test]
fn the_cosine_cycle_at_its_landmarks() {
    assert_eq!(cosine_scale(0, 500), 1.0);
    assert_eq!(cosine_scale(250, 500), 0.5);
    assert_eq!(cosine_scale(500, 500), 0.0);
    assert_eq!(cosine_scale(1000, 500), 1.0);
    assert!((cosine_scale(125, 500) - (1.0 + 0.5f64.sqrt()) / 2.0).abs() < 1e-15);
}

#[test]
fn returns_of_a_three_step_episode() {
    assert_eq!(returns(&[1.0, 2.0, 3.0], 0.5, 0.0), vec![2.75, 3.5, 3.0]);
    // a truncated episode bootstraps: G_t += γ^{T−t} v̂(S_T)
    assert_eq!(returns(&[1.0, 2.0, 3.0], 0.5, 4.0), vec![3.25, 4.5, 5.0]);
}

#[test]
fn reinforce_step_update_equals_the_pseudo_code() {
    for terminal in [true, false] {
        let (actions, theta, w, stats) = run(&mut reinforce(UpdateMode::Step, Truncation::Bootstrap, true), terminal);
        // a time-limit cut bootstraps; a terminal state does not
        let hand = hand_reinforce(&actions, UpdateMode::Step, !terminal, true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        assert_eq!(
            (stats.terminated, stats.truncated, stats.length),
            (terminal, !terminal, 3)
        );
        assert_eq!(stats.episode_return, 3.5);
    }
}

#[test]
fn reinforce_episode_update_is_the_sum_at_the_episode_parameters() {
    for terminal in [true, false] {
        let (actions, theta, w, _) = run(
            &mut reinforce(UpdateMode::Episode, Truncation::Bootstrap, true),
            terminal,
        );
        let hand = hand_reinforce(&actions, UpdateMode::Episode, !terminal, true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
    }
}

#[test]
fn reinforce_ignore_truncation_and_no_gamma_t() {
    let (actions, theta, w, _) = run(&mut reinforce(UpdateMode::Step, Truncation::Ignore, false), false);
    let hand = hand_reinforce(&actions, UpdateMode::Step, false, false);
    assert_close(&theta, &hand.theta, "θ");
    assert_close(&w, &hand.w, "w");
    // and it really differs from the bootstrapped, γ^t-weighted update
    let other = hand_reinforce(&actions, UpdateMode::Step, true, true);
    assert!((other.theta[0] - hand.theta[0]).abs() > 1e-4);
}

/// Algorithm 2, by hand, for the actions the learner took; `critic` = −1 flips the w update, and
/// `logit` puts the gradient of the taken action's logit, φ(S, A), where ∇ln π stands.
fn hand_actor_critic_with(actions: &[usize], terminal: bool, critic: f64, logit: bool) -> Hand {
    let mut hand = Hand::new();
    let mut i = 1.0;
    for t in 0..3 {
        let last = t == 2;
        // v̂(S') = 0 only when S' is terminal
        let v_next = if last && terminal { 0.0 } else { hand.v(&OBS[t + 1]) };
        let delta = REWARDS[t] + GAMMA * v_next - hand.v(&OBS[t]);
        let phi = Hand::phi(&OBS[t]);
        let glp = if logit {
            let mut g = vec![0.0; 4];
            for j in 0..2 {
                g[2 * actions[t] + j] = OBS[t][j] as f64;
            }
            g
        } else {
            hand.grad_log_pi(&OBS[t], actions[t])
        };
        for (wk, pk) in hand.w.iter_mut().zip(&phi) {
            *wk += critic * ALPHA_W * delta * pk;
        }
        for (tk, gk) in hand.theta.iter_mut().zip(&glp) {
            *tk += ALPHA_THETA * i * delta * gk;
        }
        i *= GAMMA;
    }
    hand
}

fn hand_actor_critic(actions: &[usize], terminal: bool, critic: f64) -> Hand {
    hand_actor_critic_with(actions, terminal, critic, false)
}

#[test]
fn actor_critic_equals_the_pseudo_code_and_bootstraps_only_on_truncation() {
    for terminal in [true, false] {
        let (actions, theta, w, stats) = run(&mut ActorCritic::default(), terminal);
        let hand = hand_actor_critic(&actions, terminal, 1.0);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        assert_eq!(stats.length, 3);
    }
}

/// The study's return switched on alone: Algorithm 1 with G_t replaced by the shifted sum.
#[test]
fn reinforce_with_the_shifted_return_is_algorithm_1_with_that_return() {
    for update in [UpdateMode::Step, UpdateMode::Episode] {
        let mut learner = Reinforce {
            study: StudyCode {
                shifted_return: true,
                ..StudyCode::default()
            },
            ..reinforce(update, Truncation::Ignore, true)
        };
        let (actions, theta, w, _) = run(&mut learner, false);
        let hand = hand_reinforce_with(&actions, update, &shifted_returns(&REWARDS, GAMMA), true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        let book = hand_reinforce(&actions, update, false, true);
        assert!((book.w[0] - hand.w[0]).abs() > 1e-4, "the return must matter");
    }
}

/// The study's critic: w ← w − α_w δ ∇v̂(S, w); the actor as in Algorithm 2 with that δ.
#[test]
fn actor_critic_with_the_flipped_critic_moves_w_away_from_its_target() {
    let (actions, theta, w, _) = run(
        &mut ActorCritic {
            study: StudyCode {
                flipped_critic: true,
                ..StudyCode::default()
            },
            ..Default::default()
        },
        true,
    );
    let hand = hand_actor_critic(&actions, true, -1.0);
    assert_close(&theta, &hand.theta, "θ");
    assert_close(&w, &hand.w, "w");
    let book = hand_actor_critic(&actions, true, 1.0);
    assert!((book.w[0] - hand.w[0]).abs() > 1e-4, "the sign must matter");
}

/// The study's linear policy: θ_A ← θ_A + α_θ I δ x(S) for the taken action A only (the
/// gradient of its logit), every other row unchanged.
#[test]
fn the_logit_ascent_update_raises_only_the_taken_actions_logit() {
    for backend in BACKENDS {
        let (mut lane, actions) = scripted_lane(true);
        let mut agent = agent(backend).with_study(StudyCode {
            logit_ascent: true,
            ..StudyCode::default()
        });
        lanes::episode(&mut ActorCritic::default(), &mut agent, &mut lane);
        let Some((AnyPolicy::Linear(policy), AnyValue::Fourier(value))) = agent.modules() else {
            panic!("a linear agent alone");
        };
        let theta: Vec<f64> = host(policy.theta.val()).into_iter().map(|x| x as f64).collect();
        let w: Vec<f64> = host(value.w.val()).into_iter().map(|x| x as f64).collect();
        let actions = actions.lock().expect("lock").clone();
        let hand = hand_actor_critic_with(&actions, true, 1.0, true);
        assert_close(&theta, &hand.theta, "θ");
        assert_close(&w, &hand.w, "w");
        let book = hand_actor_critic(&actions, true, 1.0);
        assert!((book.theta[0] - hand.theta[0]).abs() > 1e-5 || (book.theta[2] - hand.theta[2]).abs() > 1e-5);
    }
}

#[test]
fn logged_losses_and_non_greedy_fraction_match_a_hand_computation() {
    let (actions, _, _, stats) = run(&mut reinforce(UpdateMode::Episode, Truncation::Ignore, true), true);
    let hand = Hand::new();
    let g = returns(&REWARDS, GAMMA, 0.0);
    let (mut pl, mut vl, mut non_greedy) = (0.0, 0.0, 0);
    for t in 0..3 {
        let delta = g[t] - hand.v(&OBS[t]);
        let pi = hand.pi(&OBS[t]);
        pl += -GAMMA.powi(t as i32) * delta * pi[actions[t]].ln();
        vl += 0.5 * delta * delta;
        non_greedy += (pi[actions[t]] < pi[1 - actions[t]]) as usize;
    }
    assert!(
        (stats.policy_loss - pl / 3.0).abs() < 1e-5,
        "{} vs {}",
        stats.policy_loss,
        pl / 3.0
    );
    assert!((stats.value_loss.expect("a value") - vl / 3.0).abs() < 1e-5);
    assert_eq!(stats.non_greedy_fraction, Some(non_greedy as f64 / 3.0));
}

/// The book's box before Algorithm 1, by hand: θ ← θ + α_θ γ^t G ∇ln π(A_t|S_t, θ), with no w
/// at all; the episode's stats have no value loss.
#[test]
fn reinforce_without_baseline_equals_the_box_by_hand() {
    for backend in BACKENDS {
        for update in [UpdateMode::Step, UpdateMode::Episode] {
            let dev = backend.train_device();
            let (mut lane, actions) = scripted_lane(true);
            let policy = LinearPolicy::from_theta(THETA0.to_vec(), 2, 2, false, &dev);
            let mut agent = Agent::one(
                AnyPolicy::Linear(policy),
                AnyValue::None(NoValue { obs_dim: 2 }),
                PolicyForm::SOFTMAX,
                OptimizerKind::Sgd,
                ALPHA_THETA,
                0.0,
                &dev,
            );
            let mut learner = Reinforce {
                baseline: false,
                ..reinforce(update, Truncation::Ignore, true)
            };
            let stats = lanes::episode(&mut learner, &mut agent, &mut lane);
            let Some((AnyPolicy::Linear(policy), AnyValue::None(_))) = agent.modules() else {
                panic!("a linear policy without a value");
            };
            let theta: Vec<f64> = host(policy.theta.val()).into_iter().map(|x| x as f64).collect();
            let actions = actions.lock().expect("lock").clone();
            let g = returns(&REWARDS, GAMMA, 0.0);
            let (mut hand, start) = (Hand::new(), Hand::new());
            let mut policy_loss = 0.0;
            for t in 0..3 {
                let at = if update == UpdateMode::Step { &hand } else { &start };
                let glp = at.grad_log_pi(&OBS[t], actions[t]);
                policy_loss += -GAMMA.powi(t as i32) * g[t] * start.pi(&OBS[t])[actions[t]].ln();
                let step: Vec<f64> = glp
                    .iter()
                    .map(|gk| ALPHA_THETA * GAMMA.powi(t as i32) * g[t] * gk)
                    .collect();
                hand.theta.iter_mut().zip(step).for_each(|(tk, s)| *tk += s);
            }
            assert_close(&theta, &hand.theta, "θ");
            assert_eq!(stats.value_loss, None, "no value, no value loss");
            if update == UpdateMode::Episode {
                assert!((stats.policy_loss - policy_loss / 3.0).abs() < 1e-5);
            }
            // With the baseline the same episode moves θ otherwise.
            let with = hand_reinforce(&actions, update, false, true);
            assert!((with.theta[0] - hand.theta[0]).abs() > 1e-4, "the baseline must matter");
        }
    }
}

const LAMBDA_THETA: f64 = 0.5;
const LAMBDA_W: f64 = 0.8;

fn traced() -> ActorCritic {
    ActorCritic {
        lambda_theta: LAMBDA_THETA,
        lambda_w: LAMBDA_W,
        ..Default::default()
    }
}

/// z ← decay·z + e, in f64.
fn decay_add(z: &mut [f64], decay: f64, e: &[f64]) {
    z.iter_mut().zip(e).for_each(|(z, e)| *z = decay * *z + e);
}

fn f64s(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| x as f64).collect()
}

/// Actor-critic with eligibility traces by hand on the scripted 3-step episode (linear policy
/// and Fourier value): z^θ and z^w after each step, θ and w after each step, on both backends.
#[test]
fn actor_critic_with_traces_equals_the_box_by_hand() {
    for backend in BACKENDS {
        let (mut lane, actions) = scripted_lane(true);
        let mut agent = agent(backend);
        let mut learner = traced();
        let mut hand = Hand::new();
        let (mut z_theta, mut z_w, mut i) = (vec![0.0; 4], vec![0.0; 5], 1.0);
        for t in 0..3 {
            let ended = learner.advance(&mut agent, std::slice::from_mut(&mut lane));
            let a = actions.lock().expect("lock")[t];
            // δ, ∇v̂(S) and ∇ln π(A|S) at the parameters before the step; S' is terminal at t = 2.
            let v_next = if t == 2 { 0.0 } else { hand.v(&OBS[t + 1]) };
            let delta = REWARDS[t] + GAMMA * v_next - hand.v(&OBS[t]);
            let glp: Vec<f64> = hand.grad_log_pi(&OBS[t], a).iter().map(|g| i * g).collect();
            decay_add(&mut z_w, GAMMA * LAMBDA_W, &Hand::phi(&OBS[t]));
            decay_add(&mut z_theta, GAMMA * LAMBDA_THETA, &glp);
            hand.w.iter_mut().zip(&z_w).for_each(|(w, z)| *w += ALPHA_W * delta * z);
            hand.theta
                .iter_mut()
                .zip(&z_theta)
                .for_each(|(th, z)| *th += ALPHA_THETA * delta * z);
            i *= GAMMA;
            let Some((AnyPolicy::Linear(policy), AnyValue::Fourier(value))) = agent.modules() else {
                panic!("a linear agent alone");
            };
            assert_close(
                &f64s(&host(policy.theta.val())),
                &hand.theta,
                &format!("θ after step {t}"),
            );
            assert_close(&f64s(&host(value.w.val())), &hand.w, &format!("w after step {t}"));
            if t < 2 {
                let z = super::actor_critic::traces_of(&mut lane).expect("traces mid-episode");
                assert_close(&f64s(&z.theta.0[0]), &z_theta, &format!("z^θ after step {t}"));
                assert_close(&f64s(&z.w.0[0]), &z_w, &format!("z^w after step {t}"));
                assert!(ended.is_empty());
            } else {
                assert_eq!(ended.len(), 1, "the episode ends at the terminal state");
            }
        }
        // The traces mattered: one-step actor-critic ends elsewhere.
        let one_step = hand_actor_critic(&actions.lock().expect("lock"), true, 1.0);
        assert!((one_step.theta[0] - hand.theta[0]).abs() > 1e-5);
    }
}

/// A one-hidden-layer ReLU network and its gradient by hand, in f64: y = W₂ᵀ relu(W₁ᵀx + b₁) + b₂.
struct HandMlp {
    w1: Vec<f64>,
    b1: Vec<f64>,
    w2: Vec<f64>,
    b2: Vec<f64>,
    hidden: usize,
    d_out: usize,
}

impl HandMlp {
    fn of(l1: &burn::nn::Linear, l2: &burn::nn::Linear) -> Self {
        let bias = |l: &burn::nn::Linear| f64s(&host_param(l.bias.as_ref().expect("bias")));
        HandMlp {
            w1: f64s(&host_param(&l1.weight)),
            b1: bias(l1),
            w2: f64s(&host_param(&l2.weight)),
            b2: bias(l2),
            hidden: l1.weight.dims()[1],
            d_out: l2.weight.dims()[1],
        }
    }

    fn forward(&self, x: &[f32]) -> (Vec<f64>, Vec<f64>) {
        let pre: Vec<f64> = (0..self.hidden)
            .map(|j| {
                self.b1[j]
                    + x.iter()
                        .enumerate()
                        .map(|(i, &xi)| xi as f64 * self.w1[i * self.hidden + j])
                        .sum::<f64>()
            })
            .collect();
        let y = (0..self.d_out)
            .map(|o| {
                self.b2[o]
                    + (0..self.hidden)
                        .map(|j| pre[j].max(0.0) * self.w2[j * self.d_out + o])
                        .sum::<f64>()
            })
            .collect();
        (pre, y)
    }

    /// ∂(dyᵀ y)/∂(w1, b1, w2, b2), each row-major as the parameters are.
    fn grad(&self, x: &[f32], dy: &[f64]) -> [Vec<f64>; 4] {
        let (pre, _) = self.forward(x);
        let h: Vec<f64> = pre.iter().map(|p| p.max(0.0)).collect();
        let dh: Vec<f64> = (0..self.hidden)
            .map(|j| {
                let back: f64 = (0..self.d_out).map(|o| self.w2[j * self.d_out + o] * dy[o]).sum();
                if pre[j] > 0.0 {
                    back
                } else {
                    0.0
                }
            })
            .collect();
        let w1 = (0..x.len() * self.hidden)
            .map(|k| x[k / self.hidden] as f64 * dh[k % self.hidden])
            .collect();
        let w2 = (0..self.hidden * self.d_out)
            .map(|k| h[k / self.d_out] * dy[k % self.d_out])
            .collect();
        [w1, dh, w2, dy.to_vec()]
    }

    fn add(&mut self, c: f64, g: &[Vec<f64>; 4]) {
        for (p, g) in [&mut self.w1, &mut self.b1, &mut self.w2, &mut self.b2]
            .into_iter()
            .zip(g)
        {
            p.iter_mut().zip(g).for_each(|(p, g)| *p += c * g);
        }
    }

    fn flat(&self) -> Vec<f64> {
        [&self.w1, &self.b1, &self.w2, &self.b2]
            .into_iter()
            .flatten()
            .copied()
            .collect()
    }
}

fn mlp_flat(l1: &burn::nn::Linear, l2: &burn::nn::Linear) -> Vec<f64> {
    HandMlp::of(l1, l2).flat()
}

/// The same box with networks (hidden 3): ∇ln π and ∇v̂ by hand through the ReLU layer, the
/// traces and the parameters after each step, on both backends.
#[test]
fn actor_critic_with_traces_on_networks_equals_the_box_by_hand() {
    for backend in BACKENDS {
        let dev = backend.train_device();
        let mut rng = rand::rngs::StdRng::seed_from_u64(4);
        let policy = MlpSpec::one_layer(3, Init::Torch).build(2, 2, crate::param::Head::Policy, Some(&mut rng), &dev);
        let value = MlpSpec::one_layer(3, Init::Torch).build(2, 1, crate::param::Head::Value, Some(&mut rng), &dev);
        let (mut pi_hand, mut v_hand) = (
            HandMlp::of(&policy.layers[0], &policy.layers[1]),
            HandMlp::of(&value.layers[0], &value.layers[1]),
        );
        let mut agent = Agent::one(
            AnyPolicy::Mlp(policy),
            AnyValue::Mlp(value),
            PolicyForm::SOFTMAX,
            OptimizerKind::Sgd,
            ALPHA_THETA,
            ALPHA_W,
            &dev,
        );
        let (mut lane, actions) = scripted_lane(true);
        let mut learner = traced();
        let zeros = |m: &HandMlp| m.grad(&OBS[0], &vec![0.0; m.d_out]);
        let (mut z_theta, mut z_w, mut i) = (zeros(&pi_hand), zeros(&v_hand), 1.0);
        for t in 0..3 {
            learner.advance(&mut agent, std::slice::from_mut(&mut lane));
            let a = actions.lock().expect("lock")[t];
            let v = |m: &HandMlp, s: &[f32]| m.forward(s).1[0];
            let v_next = if t == 2 { 0.0 } else { v(&v_hand, &OBS[t + 1]) };
            let delta = REWARDS[t] + GAMMA * v_next - v(&v_hand, &OBS[t]);
            let (_, h) = pi_hand.forward(&OBS[t]);
            let m = h[0].max(h[1]);
            let e = [(h[0] - m).exp(), (h[1] - m).exp()];
            let pi = [e[0] / (e[0] + e[1]), e[1] / (e[0] + e[1])];
            // ∇ln π(a|s) = (∂h/∂θ)ᵀ (e_a − π)
            let score: Vec<f64> = (0..2).map(|b| i * ((a == b) as u8 as f64 - pi[b])).collect();
            let (g_theta, g_w) = (pi_hand.grad(&OBS[t], &score), v_hand.grad(&OBS[t], &[1.0]));
            for (z, g) in z_theta.iter_mut().zip(&g_theta) {
                decay_add(z, GAMMA * LAMBDA_THETA, g);
            }
            for (z, g) in z_w.iter_mut().zip(&g_w) {
                decay_add(z, GAMMA * LAMBDA_W, g);
            }
            pi_hand.add(ALPHA_THETA * delta, &z_theta);
            v_hand.add(ALPHA_W * delta, &z_w);
            i *= GAMMA;
            let Some((AnyPolicy::Mlp(p), AnyValue::Mlp(v))) = agent.modules() else {
                panic!("an MLP agent alone");
            };
            assert_close(
                &mlp_flat(&p.layers[0], &p.layers[1]),
                &pi_hand.flat(),
                &format!("θ after step {t}"),
            );
            assert_close(
                &mlp_flat(&v.layers[0], &v.layers[1]),
                &v_hand.flat(),
                &format!("w after step {t}"),
            );
            if t < 2 {
                // The traces, parameter by parameter in the modules' order (W₁, b₁, W₂, b₂).
                let z = super::actor_critic::traces_of(&mut lane).expect("traces mid-episode");
                for (k, (got, want)) in z.theta.0.iter().zip(&z_theta).enumerate() {
                    assert_close(&f64s(got), want, &format!("z^θ[{k}] after step {t}"));
                }
                for (k, (got, want)) in z.w.0.iter().zip(&z_w).enumerate() {
                    assert_close(&f64s(got), want, &format!("z^w[{k}] after step {t}"));
                }
            }
        }
    }
}

/// λ^θ = λ^w = 0 through the trace path (forced by a decay of 0 on a trace that is reset each
/// step) is one-step actor-critic to rounding: δ·(I ∇ln π) against ∇(I δ ln π).
#[test]
fn traces_with_zero_decay_make_the_one_step_update() {
    let (actions, theta, w, _) = run(&mut ActorCritic::default(), true);
    let mut learner = ActorCritic {
        lambda_theta: 0.0,
        lambda_w: 1e-300,
        ..Default::default()
    };
    let (traced_actions, traced_theta, traced_w, _) = run(&mut learner, true);
    assert_eq!(actions, traced_actions);
    assert_close(&traced_theta, &theta, "θ");
    assert_close(&traced_w, &w, "w");
}

/// One Gaussian step through the agent, by hand: with μ = θ_μ·x and σ = exp(θ_σ·x),
/// θ_μ ← θ_μ + α c (a − μ)/σ² x and θ_σ ← θ_σ + α c ((a − μ)²/σ² − 1) x (S&B eq. 13.8's
/// parameterisation), on both backends (ndarray forms a linear module's product on the host).
#[test]
fn a_gaussian_step_moves_mu_and_ln_sigma_along_the_score() {
    for backend in [Backend::Ndarray, Backend::Flex] {
        let dev = backend.train_device();
        let theta = [0.2f32, -0.1, 0.3, 0.1];
        let x = [0.5f32, -1.0];
        let (a, c, alpha) = (0.9f32, 1.5f32, 0.1);
        let policy = LinearPolicy::from_theta(theta.to_vec(), 2, 2, false, &dev);
        let mut agent = Agent::one(
            AnyPolicy::Linear(policy),
            AnyValue::None(NoValue { obs_dim: 2 }),
            PolicyForm::GAUSSIAN,
            OptimizerKind::Sgd,
            alpha,
            0.0,
            &dev,
        );
        let logits = agent.policy_outputs(&x, 1);
        let Pi::Gaussian { mu, sigma } = logits.pi(0) else {
            panic!("a Gaussian policy's π is a Gaussian")
        };
        let dot = |row: &[f32]| row.iter().zip(&x).map(|(t, x)| (t * x) as f64).sum::<f64>();
        assert!((mu - dot(&theta[..2])).abs() < 1e-7 && (sigma - dot(&theta[2..]).exp()).abs() < 1e-7);
        agent.ascend(logits, &[crate::env::Action::Continuous(a)], &[c], None, &[true]);
        let (d_mu, d_ln_sigma) = {
            let z = (a as f64 - mu) / sigma;
            (z / sigma, z * z - 1.0)
        };
        let Some((AnyPolicy::Linear(l), _)) = agent.modules() else {
            panic!("a run alone keeps its modules")
        };
        let got = host_param(&l.theta);
        for k in 0..4 {
            let score = if k < 2 { d_mu } else { d_ln_sigma };
            let expected = theta[k] as f64 + alpha * c as f64 * score * x[k % 2] as f64;
            assert!(
                (got[k] as f64 - expected).abs() < 1e-6,
                "{backend:?} θ[{k}]: {} vs {expected}",
                got[k]
            );
        }
        assert!(
            d_mu.abs() > 0.1 && d_ln_sigma.abs() > 0.1,
            "both parts of the step matter"
        );
    }
}
