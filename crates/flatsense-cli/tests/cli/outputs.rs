//! Files written by `flatsense plan`: non-regular targets refused and left alone, links never
//! followed, concurrent writers leaving one whole file, and no output left by a failed command.

use crate::common::*;
use std::os::unix::fs::FileTypeExt;
use std::process::Stdio;

/// A quick plan whose outputs go to `out` and `svg` (each flag only when given).
fn plan_args<'a>(out: Option<&'a str>, svg: Option<&'a str>) -> Vec<&'a str> {
    let mut args = vec!["plan", "unicycle", "--method", "as", "--seed", "3"];
    if let Some(out) = out {
        args.extend(["--out", out]);
    }
    if let Some(svg) = svg {
        args.extend(["--svg", svg]);
    }
    args
}

#[test]
fn non_regular_targets_are_refused_and_left_as_they_are() {
    let dir = temp_dir("non-regular");
    let null_link = dir.join("null");
    std::os::unix::fs::symlink("/dev/null", &null_link).expect("symlink");
    let fifo = dir.join("fifo");
    mkfifo(&fifo);
    let folder = dir.join("folder");
    std::fs::create_dir(&folder).expect("mkdir");
    let (link_s, fifo_s, folder_s) = (path_str(&null_link), path_str(&fifo), path_str(&folder));

    failure(&plan_args(Some(link_s), None), &["--out", link_s, "is a symbolic link"]);
    failure(&plan_args(None, Some(link_s)), &["--svg", link_s, "is a symbolic link"]);
    failure(&plan_args(Some(fifo_s), None), &["--out", fifo_s, "is a FIFO"]);
    failure(&plan_args(None, Some(fifo_s)), &["--svg", fifo_s, "is a FIFO"]);
    failure(&plan_args(Some(folder_s), None), &["--out", folder_s, "is a folder"]);
    // A link to a character device, followed by the experiment's folder check: refused too.
    let experiment = ["experiment", "unicycle", "--paths", "1", "--runs", "1", "--out"];
    failure(&[&experiment[..], &[link_s]].concat(), &["--out", link_s, "a symbolic link, not a folder"]);
    failure(&[&experiment[..], &[fifo_s]].concat(), &["--out", fifo_s, "a FIFO, not a folder"]);

    // A character device of its own (the null device's numbers), where this user may make one
    // (root): refused by its type, not through a link.
    let device = dir.join("device");
    let made = std::process::Command::new("mknod").arg(&device).args(["c", "1", "3"]).stderr(Stdio::null()).status();
    if made.is_ok_and(|s| s.success()) {
        failure(&plan_args(Some(path_str(&device)), None), &["--out", path_str(&device), "is a character device"]);
        assert!(std::fs::symlink_metadata(&device).expect("the device").file_type().is_char_device());
        std::fs::remove_file(&device).expect("remove the device");
    }

    assert!(std::fs::symlink_metadata(&null_link).expect("the link").file_type().is_symlink());
    assert!(std::fs::metadata("/dev/null").expect("/dev/null").file_type().is_char_device());
    assert!(std::fs::symlink_metadata(&fifo).expect("the FIFO").file_type().is_fifo());
    assert!(names(&folder).is_empty(), "the folder was written into");
    assert_eq!(names(&dir), ["fifo", "folder", "null"], "a refused command left a file");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn planted_links_are_never_followed() {
    let dir = temp_dir("links");
    let outside = dir.join("outside.txt");
    std::fs::write(&outside, "precious").expect("write");
    let out_dir = dir.join("out");
    std::fs::create_dir(&out_dir).expect("mkdir");
    // The fixed temporary names of earlier versions, and a dot-prefixed one like today's.
    for planted in ["plan.json.tmp", ".plan.json.tmp", "plan.svg.tmp", ".plan.json.flatsense-1-0-0.tmp"] {
        std::os::unix::fs::symlink(&outside, out_dir.join(planted)).expect("symlink");
    }
    let (out, svg) = (out_dir.join("plan.json"), out_dir.join("plan.svg"));
    let printed =
        one_object(&success(&[&plan_args(Some(path_str(&out)), Some(path_str(&svg)))[..], &["--json"]].concat()));
    assert_eq!(one_object(&std::fs::read_to_string(&out).expect("the plan")), printed);
    assert!(std::fs::read_to_string(&svg).expect("the figure").contains("<svg"));
    assert_eq!(std::fs::read_to_string(&outside).expect("outside"), "precious");

    // A link at the target itself is refused, and the file it points to is left alone.
    let link = out_dir.join("link.json");
    std::os::unix::fs::symlink(&outside, &link).expect("symlink");
    failure(&plan_args(Some(path_str(&link)), None), &["is a symbolic link"]);
    assert_eq!(std::fs::read_to_string(&outside).expect("outside"), "precious");
    let mut expected =
        vec![".plan.json.flatsense-1-0-0.tmp", ".plan.json.tmp", "link.json", "plan.json", "plan.json.tmp"];
    expected.extend(["plan.svg", "plan.svg.tmp"]);
    assert_eq!(names(&out_dir), expected, "a temporary file was left or a link replaced");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_svg_folder_or_a_shared_path_leaves_no_output() {
    let dir = temp_dir("staged");
    let out = dir.join("p.json");
    let out_s = path_str(&out);
    let missing = dir.join("nodir").join("p.svg");
    failure(&plan_args(Some(out_s), Some(path_str(&missing))), &["--svg", "nodir"]);
    assert!(!out.exists(), "--out was written although --svg cannot be");
    failure(&plan_args(Some(out_s), Some(out_s)), &["--svg", "--out", "name the same file"]);
    let dotted = dir.join(".").join("p.json");
    failure(&plan_args(Some(out_s), Some(path_str(&dotted))), &["name the same file"]);
    assert!(names(&dir).is_empty(), "a refused plan left {:?}", names(&dir));

    // An existing plan is kept whole when the command fails.
    std::fs::write(&out, "old plan").expect("write");
    failure(&plan_args(Some(out_s), Some(path_str(&missing))), &["--svg"]);
    assert_eq!(std::fs::read_to_string(&out).expect("kept"), "old plan");
    assert_eq!(names(&dir), ["p.json"]);
    let _ = std::fs::remove_dir_all(dir);
}

/// Writers of one `--out` at once: whatever the interleaving, the file is always one complete
/// plan (each writer renames a whole file over it) and no temporary file is left.
#[test]
fn concurrent_writers_of_one_plan_leave_one_valid_object() {
    const WRITERS: usize = 4;
    const ROUNDS: usize = 20;
    let dir = temp_dir("concurrent");
    let out = dir.join("same.json");
    for round in 0..ROUNDS {
        let children: Vec<_> = (0..WRITERS)
            .map(|w| {
                let seed = (round * WRITERS + w).to_string();
                binary()
                    .args(["plan", "unicycle", "--method", "as-fl", "--seed", &seed, "--out", path_str(&out)])
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .expect("the binary starts")
            })
            .collect();
        for child in children {
            let o = child.wait_with_output().expect("wait");
            assert_eq!(o.status.code(), Some(0), "round {round}: {}", stderr(&o));
        }
        let plan = one_object(&std::fs::read_to_string(&out).expect("the plan"));
        assert!(plan["control_points"].as_array().is_some_and(|c| c.len() == 6), "round {round}: {plan:?}");
        assert_eq!(names(&dir), ["same.json"], "round {round}: a temporary file was left");
    }
    let _ = std::fs::remove_dir_all(dir);
}
