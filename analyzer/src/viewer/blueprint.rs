//! The blueprint of the analysis, built in code from the blueprint archetypes (the SDK's
//! `rerun::blueprint` builder cannot set view properties: axis ranges, the 3D camera, the grid):
//!
//! ```text
//! ┌ tabs ─────────────────┐┌ hip_roll: angle ──────────┐┌ hip_roll: k-step error ┐
//! │ leg (3D) │ open loop  ││ measured, predicted       ││ predicted − measured   │
//! │                       │├ hip_pitch … ──────────────┤├ …                      ┤
//! │  leg, body, grid      │├ knee … ───────────────────┤├ …                      ┤
//! │                       │├ commanded duty (all joints) ───────────────────────┤
//! └───────────────────────┘└────────────────────────────────────────────────────┘
//! ```
//!
//! Every plot gets a y range from its data ([`super::y_range`]); the 3D view opens on the whole
//! leg and the body from the front left, above a 5 cm grid at the foot's height with the leg
//! straight down; the time panel opens on the `time` timeline.

use anyhow::Result;
use rerun::external::re_log_types::{
    ApplicationId, BlueprintActivationCommand, LogMsg, RecordingId,
};
use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::external::re_sdk_types::{components, datatypes};
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder};

use super::{
    DIAGNOSIS_ROOT, DUTY_RANGE, DUTY_ROOT, LEG_ROOT, OPEN_LOOP_ROOT, TIMELINE_TIME, body_outline,
    duty_lines, joint_plots, joint_root, y_range,
};
use crate::analysis::Analysis;
use minibot_log::JOINT_COUNT;

/// A view or container of the layout, with the blueprint path it is logged at.
enum Node {
    View {
        id: datatypes::Uuid,
        class: &'static str,
        name: String,
        origin: String,
        /// Property archetypes, logged at `view/<id>/<name>`.
        properties: Vec<(&'static str, Box<dyn AsComponents>)>,
    },
    Container {
        id: datatypes::Uuid,
        kind: bpc::ContainerKind,
        children: Vec<Node>,
        shares: Option<Vec<f32>>,
    },
}

impl Node {
    fn path(&self) -> String {
        match self {
            Node::View { id, .. } => format!("view/{id}"),
            Node::Container { id, .. } => format!("container/{id}"),
        }
    }

    fn log(&self, stream: &RecordingStream) -> Result<()> {
        match self {
            Node::View {
                class,
                name,
                origin,
                properties,
                ..
            } => {
                let path = self.path();
                stream.log(
                    format!("{path}/ViewContents"),
                    &bp::ViewContents::new([bpc::QueryExpression("$origin/**".into())]),
                )?;
                stream.log(
                    path.as_str(),
                    &bp::ViewBlueprint::new(bpc::ViewClass((*class).into()))
                        .with_display_name(components::Name(name.clone().into()))
                        .with_space_origin(origin.as_str()),
                )?;
                for (property, archetype) in properties {
                    stream.log(format!("{path}/{property}"), archetype.as_ref())?;
                }
            }
            Node::Container {
                kind,
                children,
                shares,
                ..
            } => {
                for child in children {
                    child.log(stream)?;
                }
                let mut arch = bp::ContainerBlueprint::new(*kind).with_contents(
                    children
                        .iter()
                        .map(|c| bpc::IncludedContent(c.path().into())),
                );
                if let Some(shares) = shares {
                    let shares = shares.iter().map(|&s| datatypes::Float32(s));
                    arch = match kind {
                        bpc::ContainerKind::Horizontal => {
                            arch.with_col_shares(shares.map(bpc::ColumnShare))
                        }
                        _ => arch.with_row_shares(shares.map(bpc::RowShare)),
                    };
                }
                if *kind == bpc::ContainerKind::Tabs
                    && let Some(first) = children.first()
                {
                    arch = arch.with_active_tab(bpc::ActiveTab(first.path().as_str().into()));
                }
                stream.log(self.path(), &arch)?;
            }
        }
        Ok(())
    }
}

fn container(kind: bpc::ContainerKind, children: Vec<Node>, shares: Option<Vec<f32>>) -> Node {
    Node::Container {
        id: datatypes::Uuid::random(),
        kind,
        children,
        shares,
    }
}

/// A time-series view of `origin` with the y range `range`; its legend in the top right corner,
/// or none (the title names the lines).
fn plot(name: String, origin: String, range: Option<[f64; 2]>, legend: bool) -> Node {
    let legend = bp::PlotLegend::new()
        .with_visible(legend)
        .with_corner(bpc::Corner2D::RightTop);
    let mut properties: Vec<(&'static str, Box<dyn AsComponents>)> =
        vec![("PlotLegend", Box::new(legend))];
    if let Some([lo, hi]) = range {
        properties.push((
            "ScalarAxis",
            Box::new(
                bp::ScalarAxis::new()
                    .with_range(components::Range1D(datatypes::Range1D([lo, hi])))
                    .with_zoom_lock(false),
            ),
        ));
    }
    Node::View {
        id: datatypes::Uuid::random(),
        class: "TimeSeries",
        name,
        origin,
        properties,
    }
}

/// The 3D view of the leg: the camera on the body and the leg from the front left and above,
/// a 5 cm grid under the foot.
fn leg_view(a: &Analysis) -> Node {
    let leg = &a.model.params;
    let reach = (leg.l2_m + leg.l3_m) as f32;
    let outline = body_outline();
    let (half_l, half_w) = (outline[0][0], outline[0][1]);
    // The box around the body (z = 0) and the leg, which reaches `reach` from the front-left
    // corner: aimed at its middle, seen from the front left and above, from ~2.5 times its size.
    let target = [half_l * 0.3, half_w * 0.3, -reach * 0.4];
    let size = (2.0 * half_l).max(2.0 * half_w + leg.d_m as f32).max(reach);
    let eye = [
        target[0] + 1.7 * size,
        target[1] + 1.5 * size,
        target[2] + 1.0 * size,
    ];
    let eye_controls = bp::EyeControls3D::new()
        .with_kind(bpc::Eye3DKind::Orbital)
        .with_position(components::Position3D::new(eye[0], eye[1], eye[2]))
        .with_look_target(components::Position3D::new(target[0], target[1], target[2]))
        .with_eye_up(components::Vector3D(datatypes::Vec3D([0.0, 0.0, 1.0])));
    let grid = bp::LineGrid3D::new()
        .with_visible(true)
        .with_spacing(0.05)
        // dot(normal, P) - d = 0: the plane z = -reach.
        .with_plane(components::Plane3D::new([0.0, 0.0, 1.0], -reach))
        .with_stroke_width(1.0)
        .with_color(components::Color::from_unmultiplied_rgba(128, 128, 128, 96));
    Node::View {
        id: datatypes::Uuid::random(),
        class: "3D",
        name: "leg: measured (blue), predicted (orange); body frame, m".into(),
        origin: LEG_ROOT.into(),
        properties: vec![
            ("EyeControls3D", Box::new(eye_controls)),
            ("LineGrid3D", Box::new(grid)),
        ],
    }
}

/// The layout of the analysis `a` (and of the nominal one beside it, with `--params`).
fn layout(a: &Analysis, nominal: Option<&Analysis>) -> Result<Node> {
    use bpc::ContainerKind::{Horizontal, Tabs, Vertical};
    let mut rows: Vec<Node> = (0..JOINT_COUNT)
        .map(|j| {
            let plots = joint_plots(a, nominal, j)?;
            let shares = (plots.len() == 2).then(|| vec![0.55, 0.45]);
            let views = plots
                .into_iter()
                .map(|p| {
                    let origin = format!("{}/{}", joint_root(&a.joint_names[j]), p.leaf);
                    let range = y_range(&p.lines, p.range);
                    plot(p.title, origin, Some(range), false)
                })
                .collect();
            Ok(container(Horizontal, views, shares))
        })
        .collect::<Result<_>>()?;
    rows.push(plot(
        "commanded duty".into(),
        DUTY_ROOT.into(),
        Some(y_range(&duty_lines(a)?, DUTY_RANGE)),
        true,
    ));
    let left = container(
        Tabs,
        vec![
            leg_view(a),
            // The open loop drifts without bound: its own view, auto-ranged, not shown first.
            plot(
                "open-loop prediction, from the first state only (rad)".into(),
                OPEN_LOOP_ROOT.into(),
                None,
                true,
            ),
            Node::View {
                id: datatypes::Uuid::random(),
                class: "TextLog",
                name: "residual diagnosis".into(),
                origin: DIAGNOSIS_ROOT.into(),
                properties: Vec::new(),
            },
        ],
        None,
    );
    let right = container(Vertical, rows, Some(vec![1.0, 1.0, 1.0, 0.7]));
    Ok(container(
        Horizontal,
        vec![left, right],
        Some(vec![0.36, 0.64]),
    ))
}

/// The blueprint messages for `application_id`.
fn messages(
    application_id: ApplicationId,
    a: &Analysis,
    nominal: Option<&Analysis>,
) -> Result<Vec<LogMsg>> {
    let (stream, storage) = RecordingStreamBuilder::new(application_id)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    // The viewer identifies blueprint data by this timeline.
    stream.set_time_sequence("blueprint", 0);
    let root = layout(a, nominal)?;
    root.log(&stream)?;
    let Node::Container { id, .. } = &root else {
        unreachable!("the layout's root is a container")
    };
    stream.log(
        "viewport",
        &bp::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(*id))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    // The views get the whole window: the blueprint tree, the selection panel and the time
    // panel's stream tree start folded (the time controls stay).
    for panel in ["blueprint_panel", "selection_panel"] {
        stream.log(
            panel,
            &bp::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed),
        )?;
    }
    stream.log(
        "time_panel",
        &bp::TimePanelBlueprint::new()
            .with_timeline(TIMELINE_TIME)
            .with_state(bpc::PanelState::Collapsed),
    )?;
    stream.flush_blocking()?;
    Ok(storage.take())
}

/// Sends the blueprint to `rec`, active and the application's default.
pub fn send(rec: &RecordingStream, a: &Analysis, nominal: Option<&Analysis>) -> Result<()> {
    let application_id = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .unwrap_or_else(|| ApplicationId::from("minibot_analyzer"));
    let msgs = messages(application_id, a, nominal)?;
    let blueprint_id = msgs
        .first()
        .map(|m| m.store_id().clone())
        .ok_or_else(|| anyhow::anyhow!("the blueprint stream wrote nothing"))?;
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
