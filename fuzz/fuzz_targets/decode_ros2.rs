//! `cargo fuzz run decode_ros2`: decoding any bytes as any bridged ROS 2 topic must not panic, and what decodes
//! must encode again.
#![no_main]
use hri_bus::msg::Time;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for (topic, _) in hri_ros2::BRIDGED {
        if let Ok(msg) = hri_ros2::decode(topic, data) {
            assert!(hri_ros2::encode(topic, &msg, Time::ZERO).is_ok());
        }
    }
});
