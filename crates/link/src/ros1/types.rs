//! What ROS 1 needs to know of each type bfuse speaks: its MD5 sum (checked by both ends of
//! a connection) and its definition (sent in the header, read by tools such as `rosbag`).
//! Sums as `rosmsg md5` prints them; definitions stripped of comments.

/// A ROS 1 message type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Ros1Type {
    pub name: &'static str,
    pub md5: &'static str,
    pub definition: &'static str,
}

/// The types bfuse publishes and subscribes to.
pub(crate) const TYPES: [Ros1Type; 10] = [
    Ros1Type {
        name: "sensor_msgs/LaserScan",
        md5: "90c7ef2dc6895d81024acba2ac42f369",
        definition: "Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n",
    },
    Ros1Type {
        name: "sensor_msgs/Range",
        md5: "c005c34273dc426c67a020a87bc24148",
        definition: "Header header\nuint8 ULTRASOUND=0\nuint8 INFRARED=1\nuint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\nfloat32 max_range\nfloat32 range\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n",
    },
    Ros1Type {
        name: "nav_msgs/Odometry",
        md5: "cd5e73d190d741a2f92e81eda573aca7",
        definition: "Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n================================================================================\nMSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n================================================================================\nMSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n================================================================================\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n================================================================================\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n================================================================================\nMSG: geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n================================================================================\nMSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n================================================================================\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
    },
    Ros1Type {
        name: "geometry_msgs/Twist",
        md5: "9f195f881246fdfa2798d1d3eebca84a",
        definition: "Vector3 linear\nVector3 angular\n================================================================================\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
    },
    Ros1Type {
        name: "geometry_msgs/TwistStamped",
        md5: "98d34b0043a2093cf9d9345ab6eef12e",
        definition: "Header header\nTwist twist\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n================================================================================\nMSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n================================================================================\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
    },
    Ros1Type {
        name: "std_msgs/Bool",
        md5: "8b94c1b53db61fb6aed406028ad6332a",
        definition: "bool data\n",
    },
    Ros1Type {
        name: "std_msgs/String",
        md5: "992ce8a1687cec8c8bd883ec73ca41d1",
        definition: "string data\n",
    },
    Ros1Type {
        name: "tf2_msgs/TFMessage",
        md5: "94810edda583a504dfda3829e70d7eec",
        definition: "geometry_msgs/TransformStamped[] transforms\n================================================================================\nMSG: geometry_msgs/TransformStamped\nHeader header\nstring child_frame_id\nTransform transform\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n================================================================================\nMSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n================================================================================\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n================================================================================\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    },
    Ros1Type {
        name: "rosgraph_msgs/Clock",
        md5: "a9c97c1d230cfc112e270351a944ee47",
        definition: "time clock\n",
    },
    Ros1Type {
        name: "nav_msgs/OccupancyGrid",
        md5: "3381f2d731d4076ec5c71b0759edbe4e",
        definition: "Header header\nMapMetaData info\nint8[] data\n================================================================================\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n================================================================================\nMSG: nav_msgs/MapMetaData\ntime map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose origin\n================================================================================\nMSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n================================================================================\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n================================================================================\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    },
];

/// The type of this name, if bfuse speaks it.
pub(crate) fn find(name: &str) -> Option<Ros1Type> {
    TYPES.into_iter().find(|t| t.name == name)
}
