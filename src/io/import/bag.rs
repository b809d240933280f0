//! ROS 2 bags (MCAP, `ros2msg` schemas, CDR messages): the topics a bag
//! holds, and positions decoded from one topic, by schema name —
//! `PointStamped`, `PoseStamped` (position), `TransformStamped`
//! (translation), `tf2_msgs/TFMessage` (one child frame's translation, or
//! a chain composed from `/tf` and `/tf_static`), `sensor_msgs/JointState`
//! (planar two-link forward kinematics). Stamps come from `header.stamp`.

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};
use serde::Serialize;

use crate::io::cdr::{
    self, JOINT_STATE, JointState, POINT_STAMPED, POSE_STAMPED, PointStamped, PoseStamped,
    TF_MESSAGE, TRANSFORM_STAMPED, TfMessage, TransformStamped,
};

/// What a bag holds on one topic.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TopicInfo {
    pub topic: String,
    /// Schema name, e.g. `geometry_msgs/msg/PoseStamped`.
    #[serde(rename = "type")]
    pub schema: String,
    pub encoding: String,
    pub messages: usize,
    /// Log times of the first and last message, nanoseconds.
    pub first_ns: Option<u64>,
    pub last_ns: Option<u64>,
}

/// The bag's topics, and the messages of the topics that were asked for.
#[derive(Clone, Debug, Default)]
pub struct Bag {
    /// Sorted by topic name.
    pub topics: Vec<TopicInfo>,
    kept: BTreeMap<String, Vec<(u64, Vec<u8>)>>,
}

/// What is wrong with a bag, or with what was asked of it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BagProblem {
    #[error("not an MCAP file (a ROS 2 bag is MCAP; bad magic bytes)")]
    NotMcap,
    #[error("truncated or corrupt MCAP file: {0}")]
    Corrupt(String),
    #[error("no topic {topic}; the bag's topics: {}", known.join(", "))]
    MissingTopic { topic: String, known: Vec<String> },
    #[error("topic {topic} has no messages")]
    EmptyTopic { topic: String },
    #[error("topic {topic} carries {schema} ({encoding}); accepted: {}", accepted.join(", "))]
    UnsupportedType {
        topic: String,
        schema: String,
        encoding: String,
        accepted: Vec<&'static str>,
    },
    #[error("topic {topic} message {index}: cannot decode CDR: {reason}")]
    BadMessage {
        topic: String,
        index: usize,
        reason: String,
    },
    #[error("topic {topic} is a TFMessage: name the child frame to follow (the hand's frame)")]
    NoFrame { topic: String },
    #[error("no transform on {topic} has the child frame {frame:?}; child frames: {}", known.join(", "))]
    UnknownFrame {
        topic: String,
        frame: String,
        known: Vec<String>,
    },
    #[error(
        "the TF tree never connects {base} to {frame} (from {frame} up: {}; frames in the bag: {})",
        walked.join(" → "), known.join(", ")
    )]
    Disconnected {
        base: String,
        frame: String,
        walked: Vec<String>,
        known: Vec<String>,
    },
    #[error("topic {topic} message {index}: no joint {joint:?}; its joints: {}", names.join(", "))]
    MissingJoint {
        topic: String,
        index: usize,
        joint: String,
        names: Vec<String>,
    },
    #[error(
        "topic {topic} is a JointState: give the robot's URDF (--urdf), or name a planar arm's shoulder and elbow joints (--robot-joints)"
    )]
    NoJoints { topic: String },
}

/// Reads a bag's topic list and keeps the messages of the topics that
/// `keep(topic, schema name)` accepts.
pub fn read_bag(bytes: &[u8], keep: &dyn Fn(&str, &str) -> bool) -> Result<Bag, BagProblem> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(BagProblem::NotMcap);
    }
    let stream = mcap::MessageStream::new(bytes).map_err(corrupt)?;
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let mut kept: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for message in stream {
        let message = message.map_err(corrupt)?;
        let channel = &message.channel;
        let info = topics
            .entry(channel.topic.clone())
            .or_insert_with(|| TopicInfo {
                topic: channel.topic.clone(),
                schema: channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                encoding: channel.message_encoding.clone(),
                messages: 0,
                first_ns: None,
                last_ns: None,
            });
        info.messages += 1;
        info.first_ns = Some(
            info.first_ns
                .map_or(message.log_time, |t| t.min(message.log_time)),
        );
        info.last_ns = Some(
            info.last_ns
                .map_or(message.log_time, |t| t.max(message.log_time)),
        );
        let schema = channel.schema.as_ref().map_or("", |s| s.name.as_str());
        if keep(&channel.topic, schema) {
            kept.entry(channel.topic.clone())
                .or_default()
                .push((message.log_time, message.data.into_owned()));
        }
    }
    Ok(Bag {
        topics: topics.into_values().collect(),
        kept,
    })
}

fn bad_message(topic: &str, index: usize, error: &::cdr::Error) -> BagProblem {
    BagProblem::BadMessage {
        topic: topic.to_owned(),
        index,
        reason: error.to_string(),
    }
}

fn corrupt(error: mcap::McapError) -> BagProblem {
    match error {
        mcap::McapError::BadMagic => BagProblem::NotMcap,
        other => BagProblem::Corrupt(other.to_string()),
    }
}

/// The message types that carry a position, by schema name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PositionType {
    Point,
    Pose,
    Transform,
    Tf,
    Joints,
}

impl PositionType {
    /// `pkg/msg/Type` (ROS 2) or `pkg/Type`.
    pub fn of_schema(schema: &str) -> Option<Self> {
        let normal = schema.replace("/msg/", "/");
        let is = |full: &str| normal == full.replace("/msg/", "/");
        if is(POINT_STAMPED) {
            Some(Self::Point)
        } else if is(POSE_STAMPED) {
            Some(Self::Pose)
        } else if is(TRANSFORM_STAMPED) {
            Some(Self::Transform)
        } else if is(TF_MESSAGE) {
            Some(Self::Tf)
        } else if is(JOINT_STATE) {
            Some(Self::Joints)
        } else {
            None
        }
    }
}

/// One position from a bag: header stamp (ns) and metres in the message's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StampedPosition {
    pub stamp_ns: i64,
    pub position_m: [f64; 3],
}

/// How to turn a topic into positions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PositionQuery {
    pub topic: String,
    /// TFMessage: the child frame to follow.
    pub frame: Option<String>,
    /// TFMessage: compose the chain from this base frame (else the child's
    /// translation in its parent, as each transform has it).
    pub base: Option<String>,
    /// JointState: the shoulder and elbow joints, by name.
    pub joints: Option<[String; 2]>,
    /// JointState: link lengths `[L1, L2]`, metres.
    pub links_m: [f64; 2],
    /// JointState: a robot's chain from its URDF; the hand is its tip
    /// (base frame), every moving joint of the chain read by name.
    pub chain: Option<SharedChain>,
}

/// A chain shared by the queries that use it; equal when it is the same chain.
#[derive(Clone, Debug)]
pub struct SharedChain(pub std::sync::Arc<crate::robot::urdf::Chain>);

impl PartialEq for SharedChain {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Bag {
    /// The topics' names.
    pub fn topic_names(&self) -> Vec<String> {
        self.topics.iter().map(|t| t.topic.clone()).collect()
    }

    fn info(&self, topic: &str) -> Result<&TopicInfo, BagProblem> {
        self.topics
            .iter()
            .find(|t| t.topic == topic)
            .ok_or_else(|| BagProblem::MissingTopic {
                topic: topic.to_owned(),
                known: self.topic_names(),
            })
    }

    /// The messages kept for `topic`, in file order.
    fn messages(&self, topic: &str) -> &[(u64, Vec<u8>)] {
        self.kept.get(topic).map_or(&[], Vec::as_slice)
    }

    /// The type of `topic`, or why it cannot give positions.
    pub fn position_type(&self, topic: &str) -> Result<PositionType, BagProblem> {
        let info = self.info(topic)?;
        PositionType::of_schema(&info.schema)
            .filter(|_| info.encoding == "cdr")
            .ok_or_else(|| BagProblem::UnsupportedType {
                topic: topic.to_owned(),
                schema: info.schema.clone(),
                encoding: info.encoding.clone(),
                accepted: vec![
                    POINT_STAMPED,
                    POSE_STAMPED,
                    TRANSFORM_STAMPED,
                    TF_MESSAGE,
                    JOINT_STATE,
                ],
            })
    }

    /// Positions of a topic (see [`PositionQuery`]), sorted by stamp.
    pub fn positions(&self, query: &PositionQuery) -> Result<Vec<StampedPosition>, BagProblem> {
        let topic = query.topic.as_str();
        let kind = self.position_type(topic)?;
        if self.info(topic)?.messages == 0 {
            return Err(BagProblem::EmptyTopic {
                topic: topic.to_owned(),
            });
        }
        let mut out = match kind {
            PositionType::Point => self.decoded(topic, |_, m: PointStamped| {
                Ok((m.header.stamp, [m.point.x, m.point.y, m.point.z]))
            })?,
            PositionType::Pose => self.decoded(topic, |_, m: PoseStamped| {
                let p = m.pose.position;
                Ok((m.header.stamp, [p.x, p.y, p.z]))
            })?,
            PositionType::Transform => self.decoded(topic, |_, m: TransformStamped| {
                let t = m.transform.translation;
                Ok((m.header.stamp, [t.x, t.y, t.z]))
            })?,
            PositionType::Joints if query.chain.is_some() => {
                let chain = query.chain.as_ref().map(|c| &c.0);
                self.decoded(topic, |index, m: JointState| {
                    let Some(chain) = chain else {
                        return Err(BagProblem::NoJoints {
                            topic: topic.to_owned(),
                        });
                    };
                    let mut q = Vec::with_capacity(chain.dof_count());
                    for dof in &chain.dofs {
                        let at = m.name.iter().position(|n| *n == dof.name);
                        q.push(
                            at.and_then(|at| m.position.get(at).copied())
                                .ok_or_else(|| BagProblem::MissingJoint {
                                    topic: topic.to_owned(),
                                    index,
                                    joint: dof.name.clone(),
                                    names: m.name.clone(),
                                })?,
                        );
                    }
                    let hand = chain.tip_position_base(&q);
                    Ok((m.header.stamp, [hand.x, hand.y, hand.z]))
                })?
            }
            PositionType::Joints => {
                let Some(joints) = &query.joints else {
                    return Err(BagProblem::NoJoints {
                        topic: topic.to_owned(),
                    });
                };
                self.decoded(topic, |index, m: JointState| {
                    let mut q = [0.0; 2];
                    for (slot, joint) in q.iter_mut().zip(joints) {
                        let at = m.name.iter().position(|n| n == joint);
                        *slot = at
                            .and_then(|at| m.position.get(at).copied())
                            .ok_or_else(|| BagProblem::MissingJoint {
                                topic: topic.to_owned(),
                                index,
                                joint: joint.clone(),
                                names: m.name.clone(),
                            })?;
                    }
                    let hand = crate::robot::planar::forward_kinematics_links(q, query.links_m);
                    Ok((m.header.stamp, [hand.x, hand.y, 0.0]))
                })?
            }
            PositionType::Tf => {
                let Some(frame) = &query.frame else {
                    return Err(BagProblem::NoFrame {
                        topic: topic.to_owned(),
                    });
                };
                match &query.base {
                    Some(base) => self.tf_chain(topic, base, frame)?,
                    None => self.tf_child(topic, frame)?,
                }
            }
        };
        out.sort_by_key(|p| p.stamp_ns);
        Ok(out)
    }

    /// Every message of `topic` decoded as `T` and turned into a stamped
    /// position by `position(message index, message)`.
    fn decoded<T: serde::de::DeserializeOwned>(
        &self,
        topic: &str,
        position: impl Fn(usize, T) -> Result<(cdr::Time, [f64; 3]), BagProblem>,
    ) -> Result<Vec<StampedPosition>, BagProblem> {
        self.messages(topic)
            .iter()
            .enumerate()
            .map(|(index, (_, data))| {
                let message = cdr::decode(data).map_err(|e| bad_message(topic, index, &e))?;
                let (stamp, position_m) = position(index, message)?;
                Ok(StampedPosition {
                    stamp_ns: stamp.to_ns(),
                    position_m,
                })
            })
            .collect()
    }

    /// What a topic offers to choose from: a TFMessage topic's links
    /// (`parent → child`, sorted), a JointState topic's joint names (of its
    /// first message); empty for other types or undecodable messages.
    pub fn choices(&self, topic: &str) -> Vec<String> {
        match self.position_type(topic) {
            Ok(PositionType::Tf) => {
                let mut links: Vec<String> = self
                    .tf_messages(topic)
                    .unwrap_or_default()
                    .iter()
                    .flat_map(|(_, m)| &m.transforms)
                    .map(|t| format!("{} → {}", t.header.frame_id, t.child_frame_id))
                    .collect();
                links.sort();
                links.dedup();
                links
            }
            Ok(PositionType::Joints) => self
                .messages(topic)
                .first()
                .and_then(|(_, data)| cdr::decode::<JointState>(data).ok())
                .map(|m| m.name)
                .unwrap_or_default(),
            _ => Vec::new(),
        }
    }

    fn tf_messages(&self, topic: &str) -> Result<Vec<(u64, TfMessage)>, BagProblem> {
        self.messages(topic)
            .iter()
            .enumerate()
            .map(|(i, (log_ns, data))| {
                cdr::decode::<TfMessage>(data)
                    .map(|m| (*log_ns, m))
                    .map_err(|e| bad_message(topic, i, &e))
            })
            .collect()
    }

    /// Every transform on `topic` whose child is `frame`: its translation.
    fn tf_child(&self, topic: &str, frame: &str) -> Result<Vec<StampedPosition>, BagProblem> {
        let mut out = Vec::new();
        let mut known = std::collections::BTreeSet::new();
        for (_, message) in self.tf_messages(topic)? {
            for t in message.transforms {
                if t.child_frame_id == frame {
                    let v = t.transform.translation;
                    out.push(StampedPosition {
                        stamp_ns: t.header.stamp.to_ns(),
                        position_m: [v.x, v.y, v.z],
                    });
                } else {
                    known.insert(t.child_frame_id);
                }
            }
        }
        if out.is_empty() {
            return Err(BagProblem::UnknownFrame {
                topic: topic.to_owned(),
                frame: frame.to_owned(),
                known: known.into_iter().collect(),
            });
        }
        Ok(out)
    }

    /// `frame`'s origin in `base`, composed along the TF tree: the static
    /// links of `/tf_static` first, then `topic`'s messages in log-time
    /// order; one sample at each message that changes a link of the chain
    /// (stamped with that link's `header.stamp`), every link at its latest value.
    fn tf_chain(
        &self,
        topic: &str,
        base: &str,
        frame: &str,
    ) -> Result<Vec<StampedPosition>, BagProblem> {
        let mut links: HashMap<String, (String, Isometry3<f64>)> = HashMap::new();
        let link = |t: &TransformStamped| {
            let v = t.transform.translation;
            let q = t.transform.rotation;
            let rotation = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
            (
                t.header.frame_id.clone(),
                Isometry3::from_parts(Translation3::new(v.x, v.y, v.z), rotation),
            )
        };
        const STATIC: &str = "/tf_static";
        if topic != STATIC {
            for (_, message) in self.tf_messages(STATIC)? {
                for t in &message.transforms {
                    links.insert(t.child_frame_id.clone(), link(t));
                }
            }
        }
        let mut messages = self.tf_messages(topic)?;
        messages.sort_by_key(|(log_ns, _)| *log_ns);
        let mut out = Vec::new();
        let mut changed: Vec<(String, i64)> = Vec::new();
        for (_, message) in &messages {
            changed.clear();
            for t in &message.transforms {
                links.insert(t.child_frame_id.clone(), link(t));
                changed.push((t.child_frame_id.clone(), t.header.stamp.to_ns()));
            }
            let Ok(chain) = chain_to(&links, base, frame) else {
                continue;
            };
            let stamp = changed
                .iter()
                .filter(|(child, _)| chain.contains(child))
                .map(|&(_, stamp)| stamp)
                .max();
            if let Some(stamp_ns) = stamp {
                let pose = chain
                    .iter()
                    .rev()
                    .fold(Isometry3::identity(), |acc, child| acc * links[child].1);
                let p = pose * Point3::origin();
                out.push(StampedPosition {
                    stamp_ns,
                    position_m: [p.x, p.y, p.z],
                });
            }
        }
        if out.is_empty() {
            let walked = chain_to(&links, base, frame).err().unwrap_or_default();
            let mut known: Vec<String> = links
                .iter()
                .flat_map(|(child, (parent, _))| [child.clone(), parent.clone()])
                .collect();
            known.sort();
            known.dedup();
            return Err(BagProblem::Disconnected {
                base: base.to_owned(),
                frame: frame.to_owned(),
                walked,
                known,
            });
        }
        Ok(out)
    }
}

/// The children on the way from `frame` up to `base` (frame first), or the
/// frames walked before the tree ended (or looped).
fn chain_to(
    links: &HashMap<String, (String, Isometry3<f64>)>,
    base: &str,
    frame: &str,
) -> Result<Vec<String>, Vec<String>> {
    let mut chain = Vec::new();
    let mut at = frame.to_owned();
    let mut walked = vec![at.clone()];
    while at != base {
        let Some((parent, _)) = links.get(&at) else {
            return Err(walked);
        };
        if chain.len() > links.len() {
            return Err(walked);
        }
        chain.push(at.clone());
        at = parent.clone();
        walked.push(at.clone());
    }
    Ok(chain)
}

/// One topic of a bag to write: schema and messages `(log time ns, CDR bytes)`.
#[derive(Clone, Debug, PartialEq)]
pub struct TopicWrite {
    pub topic: String,
    pub schema_name: &'static str,
    pub schema_text: String,
    pub messages: Vec<(u64, Vec<u8>)>,
}

/// Why a topic could not be written.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TopicWriteError {
    #[error("stamp {stamp_ns} ns is not a ROS 2 time")]
    Stamp { stamp_ns: i64 },
    /// The CDR encoder's message.
    #[error("{0}")]
    Encode(String),
}

/// A `geometry_msgs/msg/PoseStamped` topic of positions `(stamp ns,
/// [x, y, z] m)` in `frame_id`, identity orientation, logged at their stamps.
pub fn pose_topic(
    topic: &str,
    frame_id: &str,
    samples: impl IntoIterator<Item = (i64, [f64; 3])>,
) -> Result<TopicWrite, TopicWriteError> {
    let mut messages = Vec::new();
    for (stamp_ns, [x, y, z]) in samples {
        let stamp = cdr::Time::from_ns(stamp_ns)
            .filter(|_| stamp_ns >= 0)
            .ok_or(TopicWriteError::Stamp { stamp_ns })?;
        let message = PoseStamped {
            header: cdr::Header {
                stamp,
                frame_id: frame_id.to_owned(),
            },
            pose: cdr::Pose {
                position: cdr::Point3 { x, y, z },
                orientation: cdr::Quaternion {
                    w: 1.0,
                    ..cdr::Quaternion::default()
                },
            },
        };
        let data = cdr::encode(&message).map_err(|e| TopicWriteError::Encode(e.to_string()))?;
        messages.push((stamp_ns as u64, data));
    }
    Ok(TopicWrite {
        topic: topic.to_owned(),
        schema_name: POSE_STAMPED,
        schema_text: cdr::pose_stamped_schema(),
        messages,
    })
}

/// A ROS 2 bag (MCAP, profile `ros2`, zstd chunks) of the given topics,
/// messages interleaved by log time. For `simulate --raw` and tests.
pub fn bag_bytes(topics: &[TopicWrite]) -> Result<Vec<u8>, mcap::McapError> {
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("warpbench ", env!("CARGO_PKG_VERSION")))
        .create(std::io::Cursor::new(Vec::new()))?;
    let mut channels = Vec::new();
    let mut schemas: HashMap<&str, u16> = HashMap::new();
    for topic in topics {
        let schema = match schemas.get(topic.schema_name) {
            Some(&id) => id,
            None => {
                let id = writer.add_schema(
                    topic.schema_name,
                    "ros2msg",
                    topic.schema_text.as_bytes(),
                )?;
                schemas.insert(topic.schema_name, id);
                id
            }
        };
        channels.push(writer.add_channel(schema, &topic.topic, "cdr", &BTreeMap::new())?);
    }
    let mut all: Vec<(u64, usize, &[u8])> = topics
        .iter()
        .enumerate()
        .flat_map(|(i, t)| {
            t.messages
                .iter()
                .map(move |(log, d)| (*log, i, d.as_slice()))
        })
        .collect();
    all.sort_by_key(|&(log, i, _)| (log, i));
    for (sequence, (log_time, topic, data)) in all.into_iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: channels[topic],
            sequence: sequence as u32,
            log_time,
            publish_time: log_time,
        };
        writer.write_to_known_channel(&header, data)?;
    }
    writer.finish()?;
    Ok(writer.into_inner().into_inner())
}
