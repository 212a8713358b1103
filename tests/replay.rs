use soccer_engine::eval::{Controller, evaluate};
use soccer_engine::interrupt::Stop;
use soccer_engine::replay::{self, Trajectory, render};
use soccer_engine::robot::Robot;

/// Frames of a GIF, counted by decoding every one.
fn gif_frames(bytes: &[u8]) -> (usize, (u16, u16)) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(bytes).expect("a GIF header");
    let size = (d.width(), d.height());
    let mut n = 0;
    while d.read_next_frame().expect("a frame").is_some() {
        n += 1;
    }
    (n, size)
}

#[test]
fn a_replay_plays_the_trial_exactly_as_eval_does_and_draws_it() {
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let scenario = crate::util::first_of_eval_200(4);
    let policy = Controller::from_checkpoint("policies/walk_prior.bin".as_ref()).expect("reads");
    let rows =
        evaluate(&scenario, &robot, &policy, Some(30.0), (4, 2), &Stop::new()).expect("evaluates");
    for row in &rows {
        let t = replay::record(&scenario, &robot, &policy, Some(30.0), row.index).expect("plays");
        assert_eq!(&t.row, row, "the replay's row is the eval row");
        let last = t.steps.last().expect("steps");
        assert!((last.t - row.time_s).abs() < 1e-9, "ends at the row's time");
        assert_eq!(last.touches, row.touches);
        assert_eq!(t.steps[0].t, 0.0);
        assert_eq!(t.steps[0].bodies.len(), t.bodies.len());
        assert_eq!(
            t.steps[1].action.len(),
            15,
            "12 residuals and 3 command scales"
        );
        // The trajectory file reads back as written.
        let back = Trajectory::from_json(&t.to_json()).expect("reads back");
        assert_eq!(back, t);
    }
    // The first trial as a GIF: one frame per tenth of a second and the last, every one decodes.
    let t = replay::record(&scenario, &robot, &policy, Some(30.0), 0).expect("plays");
    let (bytes, frames) = render::gif(&t).expect("draws");
    let expected = render::frame_steps(&t).len();
    assert_eq!(frames, expected);
    let end = t.steps.last().unwrap().t;
    assert!(
        frames == (end * render::FPS).floor() as usize + 1
            || frames == (end * render::FPS).floor() as usize + 2,
        "{frames} frames for {end} s"
    );
    assert_eq!(
        gif_frames(&bytes),
        (
            frames,
            (render::FRAME_SIZE.0 as u16, render::FRAME_SIZE.1 as u16)
        )
    );
    // The stored form for reports draws the same number of frames.
    let (_, stored_frames) = render::gif(&t.for_pictures()).expect("draws");
    assert_eq!(stored_frames, frames);
    // A filmstrip of key frames, starting and ending where the trial does.
    let keys = t.key_times(render::STRIP_FRAMES);
    assert_eq!(keys.first(), Some(&0.0));
    assert_eq!(keys.last(), Some(&end));
    let strip = render::filmstrip(&t).expect("draws");
    assert!(strip.svg.starts_with("<svg"), "an SVG document");
    assert_eq!(strip.size.1, 300 * keys.len().div_ceil(2) as u32);
    // An odd number of key frames leaves the last panel white, not black.
    let odd = (2..=t.steps.len())
        .map(|n| Trajectory {
            steps: t.steps[..n].to_vec(),
            ..t.clone()
        })
        .find(|u| u.key_times(render::STRIP_FRAMES).len() % 2 == 1)
        .expect("a prefix with an odd number of key frames");
    let png = render::filmstrip(&odd).expect("draws").png;
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).expect("a frame");
    let channels = info.line_size / info.width as usize;
    let at = |x: u32, y: u32| {
        let k = y as usize * info.line_size + x as usize * channels;
        pixels[k..k + 3].to_vec()
    };
    let (w, h) = (info.width, info.height);
    assert_eq!(
        at(w - 10, h - 10),
        vec![255, 255, 255],
        "the empty panel is white"
    );
}

#[test]
fn replaying_a_trial_that_does_not_exist_names_the_range() {
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let scenario = crate::util::first_of_eval_200(2);
    let err = replay::record(&scenario, &robot, &Controller::GaitOnly, Some(1.0), 2)
        .expect_err("no trial 2");
    assert!(
        err.contains("trial 2 does not exist") && err.contains("0 to 1"),
        "{err}"
    );
}

#[test]
fn reports_replay_the_first_success_fall_and_timeout_and_the_weakest_cells_failure() {
    use soccer_engine::eval::TrialRow;
    use soccer_engine::task::rewards::End;
    let scenario = crate::util::first_of_eval_200(8);
    let positions = scenario.evaluation_positions().unwrap().unwrap();
    let cells = |i: usize| soccer_engine::eval::cells_of(&scenario, positions[i]);
    let row = |i: usize, outcome: End| TrialRow {
        index: i,
        x: positions[i].x,
        y: positions[i].y,
        cells: cells(i),
        outcome,
        time_s: 1.0,
        attempts: 0,
        touches: 0,
    };
    let outcomes = [
        End::Fall,
        End::Goal,
        End::Fall,
        End::Timeout,
        End::Goal,
        End::Goal,
        End::Timeout,
        End::Goal,
    ];
    let rows: Vec<TrialRow> = outcomes
        .iter()
        .enumerate()
        .map(|(i, &o)| row(i, o))
        .collect();
    let picks = replay::picks(&scenario, &rows);
    assert_eq!(picks[0], (1, replay::Pick::FirstSuccess));
    assert_eq!(picks[1], (0, replay::Pick::FirstFall));
    assert_eq!(picks[2], (3, replay::Pick::FirstTimeout));
    // Each trial once.
    let mut trials: Vec<usize> = picks.iter().map(|p| p.0).collect();
    trials.dedup();
    assert_eq!(trials.len(), picks.len());
    if let Some((trial, replay::Pick::WeakestCellFailure(cell))) = picks.get(3) {
        assert!(!rows[*trial].scored());
        assert_eq!(&rows[*trial].cells[0], cell);
    }
}
