use crate::common::*;

/// Number of images in a GIF file (image descriptors), by walking its blocks.
fn gif_frames(bytes: &[u8]) -> usize {
    assert!(
        bytes.starts_with(b"GIF89a") || bytes.starts_with(b"GIF87a"),
        "not a GIF"
    );
    let mut i = 13;
    let flags = bytes[10];
    if flags & 0x80 != 0 {
        i += 3 << ((flags & 7) + 1);
    }
    let skip_sub_blocks = |mut i: usize| {
        while bytes[i] != 0 {
            i += bytes[i] as usize + 1;
        }
        i + 1
    };
    let mut frames = 0;
    loop {
        match bytes[i] {
            0x21 => i = skip_sub_blocks(i + 2),
            0x2C => {
                frames += 1;
                let local = bytes[i + 9];
                i += 10;
                if local & 0x80 != 0 {
                    i += 3 << ((local & 7) + 1);
                }
                i = skip_sub_blocks(i + 1);
            }
            0x3B => return frames,
            b => panic!("unexpected GIF block 0x{b:02x} at {i}"),
        }
    }
}

#[test]
fn render_writes_one_frame_per_state_and_a_replayable_csv() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    for (model, env) in [
        ("models/acrobot-reinforce-mlp.pgrad", "acrobot"),
        ("models/cartpole-reinforce-linear.pgrad", "cartpole"),
    ] {
        let gif = tmp.path().join(format!("{env}.gif"));
        let csv = tmp.path().join(format!("{env}.csv"));
        let o = run(&[
            "render",
            repo(model).to_str().expect("utf-8"),
            "--out",
            gif.to_str().expect("utf-8"),
            "--csv",
            csv.to_str().expect("utf-8"),
            "--max-steps",
            "60",
            "--stochastic",
            "--seed",
            "3",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let steps = std::fs::read_to_string(&csv).expect("csv").lines().count() - 1;
        assert!(steps > 0 && steps <= 60);
        assert_eq!(gif_frames(&std::fs::read(&gif).expect("gif")), steps + 1, "{env}");
        assert!(stdout(&o).contains(&format!("{} frames", steps + 1)), "{}", stdout(&o));
        let v = run(&[
            "verify-env",
            "--env",
            env,
            csv.to_str().expect("utf-8"),
            "--tolerance",
            "0",
        ]);
        assert_eq!(v.status.code(), Some(0), "{}", stderr(&v));
    }
    let svg = tmp.path().join("strip.svg");
    let o = run(&[
        "render",
        repo("models/cartpole-reinforce-mlp.pgrad").to_str().expect("utf-8"),
        "--out",
        svg.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("<svg"));
    assert_input_error(
        &run(&[
            "render",
            repo("models/cartpole-reinforce-mlp.pgrad").to_str().expect("utf-8"),
            "--out",
            "x.mp4",
        ]),
        ".gif or .svg",
    );
    assert_input_error(
        &run(&[
            "render",
            tmp.path().join("none").to_str().expect("utf-8"),
            "--out",
            "x.gif",
        ]),
        "no checkpoint",
    );
}
